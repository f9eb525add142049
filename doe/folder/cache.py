"""The user's cache: results that depend only on what they are computed from, shared by every folder.

Where it lives (:func:`cache_root`):

* ``$HOBM_DOE_CACHE_DIR`` when set; the values ``off``, ``0``, ``false``,
  ``no`` and ``none`` (any case) switch the cache off: nothing is read or written;
* else ``$XDG_CACHE_HOME/hobm-doe``, else ``~/.cache/hobm-doe``.

An entry is a folder ``<root>/<kind>/<key>/`` (``key``: a
:func:`doe.folder.keys.content_key` of everything the entry is computed from,
the code included) holding ``data.npz`` (the entry's arrays) and
``entry.json`` (its format, kind, key, scalars and the sha256 of the scalars
and the data bytes together). Each file is written atomically
(:func:`doe.folder.atomic.write_bytes_atomic`), the data first. On reuse the
digest is computed again: an entry that was corrupted, edited, half-written or
written by another version is not trusted; the caller computes the result and
writes the entry anew. Deleting the folder clears the cache; nothing in it is
needed. A cache that cannot be written (a read-only home) is skipped: the run
goes on without it.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from pathlib import Path
from typing import Any

__all__ = ["CACHE_ENV", "DISABLED", "cache_root", "entry_folder", "read_entry", "write_entry"]

#: the environment variable naming the cache folder (or switching the cache off)
CACHE_ENV = "HOBM_DOE_CACHE_DIR"
#: values of :data:`CACHE_ENV` that switch the cache off
DISABLED = ("off", "0", "false", "no", "none")

ENTRY_FORMAT = "hobm-doe-cache"
ENTRY_VERSION = 1
DATA_NAME = "data.npz"
ENTRY_NAME = "entry.json"

_KEY_RE = re.compile(r"[0-9a-f]{64}")
_KIND_RE = re.compile(r"[a-z][a-z0-9_-]*")


def cache_root() -> Path | None:
    """The cache folder (module docstring), or None when the cache is switched off."""
    env = os.environ.get(CACHE_ENV, "").strip()
    if env:
        return None if env.lower() in DISABLED else Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME", "").strip()
    # the XDG base-directory rule: a relative XDG_CACHE_HOME is ignored
    base = Path(xdg) if xdg and os.path.isabs(xdg) else Path.home() / ".cache"
    return base / "hobm-doe"


def entry_folder(kind: str, key: str) -> Path | None:
    """``<root>/<kind>/<key>``, or None when the cache is off (or ``kind``/``key`` is no plain name)."""
    root = cache_root()
    if root is None or not _KIND_RE.fullmatch(kind) or not _KEY_RE.fullmatch(key):
        return None
    return root / kind / key


def _digest(meta: Any, data: bytes) -> str:
    h = hashlib.sha256()
    text = json.dumps(meta, sort_keys=True, allow_nan=True).encode()
    h.update(len(text).to_bytes(8, "little") + text)
    h.update(data)
    return h.hexdigest()


def read_entry(kind: str, key: str) -> tuple[Any, bytes] | None:
    """The scalars and data bytes of entry ``kind/key`` if it is there and verifies, else None."""
    folder = entry_folder(kind, key)
    if folder is None:
        return None
    try:
        doc = json.loads((folder / ENTRY_NAME).read_text(encoding="utf-8"))
        data = (folder / DATA_NAME).read_bytes()
    except (OSError, ValueError, RecursionError):
        return None
    if not (isinstance(doc, dict) and doc.get("format") == ENTRY_FORMAT and doc.get("version") == ENTRY_VERSION
            and doc.get("kind") == kind and doc.get("key") == key and "meta" in doc):
        return None
    if doc.get("sha256") != _digest(doc["meta"], data):
        return None
    return doc["meta"], data


def write_entry(kind: str, key: str, meta: Any, data: bytes) -> Path | None:
    """Write entry ``kind/key`` (module docstring); its folder, or None if the cache is off or unwritable."""
    from doe.folder.atomic import OutputError, write_bytes_atomic, write_text_atomic

    folder = entry_folder(kind, key)
    if folder is None:
        return None
    doc = {"format": ENTRY_FORMAT, "version": ENTRY_VERSION, "kind": kind, "key": key,
           "sha256": _digest(meta, data), "meta": meta}
    try:
        text = json.dumps(doc, sort_keys=True, allow_nan=True) + "\n"
        write_bytes_atomic(folder / DATA_NAME, data)
        write_text_atomic(folder / ENTRY_NAME, text)
    except (OSError, OutputError, ValueError, TypeError):
        return None
    return folder
