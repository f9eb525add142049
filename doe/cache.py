"""Content keys of derived outputs: reuse a file while what it was made from is unchanged.

Each derived output of a results folder (the surrogate and limit checks, the
workspace analysis, its maps, the report and its figures) is made from inputs
that can be named: tables, the study's hash, the task geometry, the code that
makes it. :func:`key` hashes those inputs; :class:`Ledger` records, in
``DIR/.doe-cache.json``, for each output the key it was made from and the
sha256 of every file written. An output is :meth:`Ledger.fresh` only if its
recorded key is the key of the inputs now *and* every recorded file is still
there with its recorded content, so an edited, deleted or half-written file is
never taken for a current one: a changed input remakes exactly the outputs
whose key it enters, and nothing else.

>>> k = key("fit", study_hash, file_digest(out / "results.csv"))      # doctest: +SKIP
>>> ledger = Ledger(out)                                              # doctest: +SKIP
>>> if not ledger.fresh("fit", k):                                    # doctest: +SKIP
...     write_things(); ledger.record("fit", k, [out / "surrogate.json"])
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any, Iterable

#: name of the ledger file in a results folder (internal, like runs.sqlite)
LEDGER_NAME = ".doe-cache.json"
#: bump when what an output is made from changes in a way the inputs do not show
FORMAT = 1


def file_digest(path) -> str:
    """sha256 of a file's bytes (``"missing"`` if it does not exist)."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except FileNotFoundError:
        return "missing"


def code_digest(*packages: str) -> str:
    """sha256 of the Python sources of ``packages`` (dotted names): a code change remakes outputs.

    Reads the ``.py`` files of each package's folder (not sub-packages' imports),
    without importing the package.
    """
    import importlib.util

    h = hashlib.sha256()
    for name in packages:
        spec = importlib.util.find_spec(name)
        if spec is None or not spec.submodule_search_locations:
            origin = spec.origin if spec is not None else None
            files = [Path(origin)] if origin else []
        else:
            files = sorted(p for d in spec.submodule_search_locations for p in Path(d).glob("*.py"))
        for f in files:
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def _canonical(obj: Any):
    """A JSON-able form of ``obj`` in which equal inputs give equal text."""
    if isinstance(obj, Path):
        return {"file": file_digest(obj)}
    if isinstance(obj, (bytes, bytearray)):
        return {"bytes": hashlib.sha256(bytes(obj)).hexdigest()}
    if hasattr(obj, "tobytes") and hasattr(obj, "dtype"):  # numpy arrays and scalars
        return {"array": str(obj.dtype), "shape": list(getattr(obj, "shape", ())),
                "sha256": hashlib.sha256(obj.tobytes()).hexdigest()}
    if isinstance(obj, dict):
        return {str(k): _canonical(v) for k, v in sorted(obj.items(), key=lambda kv: str(kv[0]))}
    if isinstance(obj, (list, tuple)):
        return [_canonical(v) for v in obj]
    if isinstance(obj, float):
        return repr(obj)  # exact, and NaN/inf stay JSON-able
    if obj is None or isinstance(obj, (str, int, bool)):
        return obj
    return repr(obj)


def key(name: str, *inputs: Any) -> str:
    """The content key of output ``name`` made from ``inputs``.

    Parameters
    ----------
    name : str
        What is made (``"fit"``, ``"workspace"``, ``"report"``...).
    *inputs
        What it is made from: numbers, strings, dicts and lists of them, numpy
        arrays, bytes, or a :class:`~pathlib.Path` (its file's content).

    Returns
    -------
    str
        A sha256 hex digest; equal inputs give equal keys.
    """
    blob = json.dumps([FORMAT, name, _canonical(list(inputs))], sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()


class Ledger:
    """The record of which outputs of a folder were made from which key (``DIR/.doe-cache.json``).

    Parameters
    ----------
    folder : str or Path
        A results folder.
    """

    def __init__(self, folder):
        self.folder = Path(folder)
        self.path = self.folder / LEDGER_NAME
        try:
            data = json.loads(self.path.read_text())
            self.entries: dict[str, dict] = dict(data.get("outputs", {})) if data.get("format") == FORMAT else {}
        except (FileNotFoundError, ValueError, AttributeError):
            self.entries = {}

    def fresh(self, name: str, key_: str) -> bool:
        """Whether output ``name`` was made from ``key_`` and its files are as written then."""
        e = self.entries.get(name)
        if e is None or e.get("key") != key_:
            return False
        return all(file_digest(self.folder / rel) == digest for rel, digest in e.get("files", {}).items())

    def record(self, name: str, key_: str, files: Iterable) -> None:
        """Note that output ``name`` was made from ``key_`` and wrote ``files`` (saved at once)."""
        rel = {}
        for f in files:
            p = Path(f)
            p = p if p.is_absolute() else self.folder / p
            rel[os.path.relpath(p, self.folder)] = file_digest(p)
        self.entries[name] = {"key": key_, "files": dict(sorted(rel.items()))}
        self._save()

    def forget(self, name: str) -> None:
        """Drop output ``name`` (its files were removed or are being remade)."""
        if self.entries.pop(name, None) is not None:
            self._save()

    def _save(self) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_name(self.path.name + ".tmp")
        tmp.write_text(json.dumps({"format": FORMAT, "outputs": self.entries}, indent=1, sort_keys=True) + "\n")
        os.replace(tmp, self.path)


__all__ = ["key", "file_digest", "code_digest", "Ledger", "LEDGER_NAME"]
