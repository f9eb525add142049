"""Content keys: what a derived file of a results folder is made from, as one sha256.

:func:`content_key` hashes files by their bytes and values exactly;
:func:`code_version` stands for the code that computes and draws;
:func:`report_key` covers every file a report may read.
"""

from __future__ import annotations

import fnmatch
import hashlib
import json
import os
from pathlib import Path
from typing import Any

from doe.folder.manifest import MANIFEST_NAME

def content_key(*parts: Any) -> str:
    """sha256 (hex) of ``parts``: what a derived file is made from.

    Each part may be ``str`` or ``bytes`` (hashed as is), a :class:`pathlib.Path`
    (the file's bytes; a missing file hashes as missing), ``None``, or anything
    :func:`json.dumps` can write with sorted keys (numbers, lists, dicts), in
    which numpy arrays and scalars are hashed by dtype, shape and bytes (never
    by a printed, possibly abbreviated form) and a nested ``Path`` by its
    file's bytes. Floats are written exactly (``repr``). Parts are
    length-prefixed, so ``("ab", "c")`` and ``("a", "bc")`` differ.

    Examples
    --------
    >>> key = content_key(study_hash, Path(out, "results.csv"), code_version())  # doctest: +SKIP
    """
    h = hashlib.sha256()
    for part in parts:
        if isinstance(part, Path):
            try:
                streamed = _with_file(h, part)
                if streamed is not None:
                    h = streamed
                    continue
                data = b"F" + part.read_bytes()
            except FileNotFoundError:
                data = b"M"
        elif isinstance(part, bytes):
            data = b"B" + part
        elif isinstance(part, str):
            data = b"S" + part.encode("utf-8", "surrogatepass")
        else:
            data = b"J" + json.dumps(part, sort_keys=True, default=_json_part, allow_nan=True).encode()
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()


def _with_file(h, path: Path):
    """A copy of ``h`` with ``path``'s part added as :func:`content_key` hashes it, read a block at a time.

    The part is the length, ``F`` and the file's bytes, so a 10^5-run results.csv is
    never held whole. None when the file's length changed while it was read (the
    caller then hashes it whole).
    """
    out = h.copy()
    with open(path, "rb") as fh:
        size = os.fstat(fh.fileno()).st_size
        out.update((1 + size).to_bytes(8, "little"))
        out.update(b"F")
        got = 0
        while chunk := fh.read(1 << 20):
            out.update(chunk)
            got += len(chunk)
    return out if got == size else None


def _json_part(obj: Any):
    """What :func:`content_key` hashes for a value :func:`json.dumps` cannot write."""
    if hasattr(obj, "dtype") and hasattr(obj, "tobytes"):  # numpy arrays and scalars
        import numpy as np

        a = np.ascontiguousarray(obj)
        return {"ndarray": str(a.dtype), "shape": list(a.shape),
                "sha256": hashlib.sha256(a.tobytes()).hexdigest()}
    if isinstance(obj, Path):
        try:
            with open(obj, "rb") as fh:
                return {"file": hashlib.file_digest(fh, "sha256").hexdigest()}
        except FileNotFoundError:
            return {"file": None}
    if isinstance(obj, (set, frozenset)):
        return sorted(obj, key=repr)
    return str(obj)


_CODE_VERSION: str | None = None


def code_version() -> str:
    """The package version and a sha256 of the source of ``doe``, ``surrogate`` and ``sim_backend``.

    Part of the key of anything drawn or computed by the code (figures, maps):
    editing the code, even without a new version number, changes it. Computed
    once per process.
    """
    global _CODE_VERSION
    if _CODE_VERSION is None:
        from doe import __version__

        h = hashlib.sha256(__version__.encode())
        here = Path(__file__).resolve().parents[2]
        for pkg in ("doe", "surrogate", "sim_backend"):
            for f in sorted((here / pkg).rglob("*")):
                if f.suffix in (".py", ".xml", ".toml") and f.is_file():
                    h.update(str(f.relative_to(here)).encode() + b"\0" + f.read_bytes())
        _CODE_VERSION = f"{__version__}+{h.hexdigest()[:16]}"
    return _CODE_VERSION


#: files of a results folder the report is not made from: its own outputs, what changes on
#: every invocation (timings.json), and what is internal (the store, its lock, the manifest)
_NOT_REPORT_INPUTS = ("report.html", "figures/*", "timings.json", "runs.sqlite*", "runs.lock", MANIFEST_NAME)


def report_key(folder) -> str:
    """Content key of ``folder``'s report and figures: every file they may read, and the code.

    Every file of the folder counts (tables, ``study.json``, surrogates, traces,
    workspace maps...) except the report's own outputs (``report.html``,
    ``figures/``), ``timings.json`` (rewritten by every invocation), the store,
    its lock, the manifest and hidden files (temporary files of writers).
    """
    folder = Path(folder)
    inputs = []
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder).as_posix()
        if (not p.is_file() or any(part.startswith(".") for part in Path(rel).parts)
                or any(fnmatch.fnmatchcase(rel, pat) for pat in _NOT_REPORT_INPUTS)):
            continue
        inputs.extend((rel, p))
    return content_key("report", code_version(), *inputs)
