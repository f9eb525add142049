"""The public names of :mod:`doe.folder`, where docs/outputs.md and notebooks import them from.

:mod:`doe.folder.atomic` writes files atomically and keeps names inside the
folder; :mod:`doe.folder.manifest` records every derived file under the key of
what it was made from (:class:`Manifest`; the keys: :func:`content_key`,
:func:`code_version`, :func:`report_key` of :mod:`doe.folder.keys`).
"""

from doe.folder.atomic import (OutputError, atomic_path, safe_child, safe_name, stage_files, write_bytes_atomic,
                               write_csv, write_json, write_text_atomic)
from doe.folder.keys import code_version, content_key, report_key
from doe.folder.manifest import CAMPAIGN_OUTPUTS, DERIVED_OUTPUTS, MANIFEST_NAME, MAP_OUTPUTS, REPORT_OUTPUTS, Manifest

__all__ = ["OutputError", "write_bytes_atomic", "write_text_atomic", "write_csv", "write_json",
           "atomic_path", "stage_files", "safe_name", "safe_child", "content_key", "code_version", "report_key",
           "Manifest", "MANIFEST_NAME", "CAMPAIGN_OUTPUTS", "MAP_OUTPUTS", "REPORT_OUTPUTS", "DERIVED_OUTPUTS"]
