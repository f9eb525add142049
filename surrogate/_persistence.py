"""Reading a surrogate file of any kind (format in docs/surrogate.md).

Each kind writes its own document (``Surrogate._document``) with the helpers of
:mod:`surrogate._jsonio` and reads it back in its ``_from_document``; this module
checks the format and version and dispatches on the document's ``kind``
(absent: the paper's quadratic).
"""

from __future__ import annotations

from surrogate import _jsonio
from surrogate._jsonio import FORMAT_NAME, FORMAT_VERSION
from surrogate.base import Surrogate
from surrogate.errors import SurrogateError
from surrogate.kinds import KINDS
from surrogate._schema import check_verification
from surrogate.surface import CODING_RULE


def to_dict(rs: Surrogate) -> dict:
    """The JSON document of a surrogate, as plain Python objects."""
    return rs.to_dict()


def save(rs: Surrogate, path) -> None:
    """Write ``rs`` to ``path`` as JSON (UTF-8, indented)."""
    rs.save(path)


def from_dict(doc: dict, source: str = "<dict>") -> Surrogate:
    """Rebuild a surrogate from its document; ``source`` names it in errors."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT_NAME:
        found = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise SurrogateError(f"{source}: not a {FORMAT_NAME} file (format: {found!r})")
    if doc.get("version") != FORMAT_VERSION:
        raise SurrogateError(
            f"{source}: {FORMAT_NAME} version {doc.get('version')!r} is not supported "
            f"(this hobm-doe reads version {FORMAT_VERSION})"
        )
    kind = doc.get("kind", "quadratic")
    if not isinstance(kind, str) or kind not in KINDS:
        raise SurrogateError(f"{source}: surrogate kind {kind!r} is unknown; this hobm-doe reads "
                             f"{', '.join(KINDS)}")
    try:
        rs = KINDS[kind].cls._from_document(doc)
        rs.verification = check_verification(doc.get("verification"))
        return rs
    except SurrogateError as exc:
        raise SurrogateError(f"{source}: invalid {FORMAT_NAME} file: {exc}") from None
    except (KeyError, TypeError, ValueError, IndexError, ArithmeticError, RecursionError) as exc:
        # the kinds check their fields first (surrogate._schema); this is the last net
        what = f"missing key {exc}" if isinstance(exc, KeyError) else str(exc).splitlines()[0]
        raise SurrogateError(f"{source}: invalid {FORMAT_NAME} file: {what}") from None


def load(path) -> Surrogate:
    """Read a surrogate written by :meth:`Surrogate.save` (any kind).

    Needs neither refitting, the simulator nor the study.

    Raises
    ------
    SurrogateError
        The file is missing, unreadable, not JSON, or not a valid surrogate file;
        the message names the file.
    """
    return from_dict(_jsonio.read(path), str(path))


__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "CODING_RULE", "from_dict", "load", "save", "to_dict"]
