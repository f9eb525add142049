"""A ``doe run`` of a finished folder with nothing changed: answered from the manifest alone.

After a complete ``doe run`` (campaign, maps and report, no error, local
executor), :func:`record` stores in ``manifest.json`` a *run record*: a key
(:func:`doe.outputs.content_key`) of everything the folder's files are made
from that can be known without importing the model —

* the study file's bytes and the path it was given as (``study.json`` holds it),
* the code (:func:`doe.outputs.code_version`: ``doe``, ``surrogate`` and
  ``sim_backend``, with the models' MJCF sources),
* the versions of Python and of the libraries that shape the numbers, tables
  or figures (:data:`DISTRIBUTIONS`, MuJoCo's among them: the model's
  fingerprint holds it),
* the model's registry entry, the options of the call (``--workers``,
  ``--executor``, ``--scheduler``, batch size, ``--svg``) and the cores this process may use —

and the size and sha256 of every file the run left in the folder (all but
``timings.json``, the store, its lock and the manifest; hidden files are
writers' temporary files and do not count).

The next ``doe run`` computes the key first (:func:`probe`). When it is the
recorded one and the folder holds exactly the recorded files, unchanged
(none edited, none missing, none added), every content key of the full path
would match too, so :func:`reuse` only writes this invocation's
``timings.json`` and returns: neither the model (MuJoCo), numpy, pandas, the
surrogate nor matplotlib is imported, and every other file stays byte for byte
(``manifest.json`` changes only in ``timings.json``'s entry). Anything else
takes the full path, which reuses by content what it can
(:class:`doe.outputs.Manifest`). Only models of this package qualify (their
source is in the code version); any other session that saves the manifest
(``doe report``, ``doe augment``, a failed run) drops the record.
"""

from __future__ import annotations

import hashlib
import os
import platform
import time
import tomllib
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from doe.execution import cores
from doe.folder.keys import code_version, content_key
from doe.folder.manifest import MANIFEST_NAME, Manifest
from doe.summary import RunSummary, Timings

#: distributions whose versions may change a number, a table or a figure of a folder
DISTRIBUTIONS = ("hobm-doe", "mujoco", "numpy", "scipy", "pandas", "statsmodels", "scikit-learn", "pyDOE3",
                 "matplotlib", "pillow", "kiwisolver", "contourpy", "fonttools")

#: files of a folder a run record does not cover: rewritten by every run, or internal
_NOT_RECORDED = ("timings.json", MANIFEST_NAME, "runs.lock")
_STORE_PREFIX = "runs.sqlite"

#: bump when the record's meaning changes
_RECORD_VERSION = 1


@dataclass(frozen=True)
class Probe:
    """What a ``doe run`` will be made from, keyed before anything heavy is imported.

    Attributes
    ----------
    path : Path
        The study file as given.
    text : bytes
        Its content when the key was made.
    out : Path
        The output folder.
    key : str
        The run key (module docstring).
    """

    path: Path
    text: bytes
    out: Path
    key: str


def probe(study, out=None, workers=None, executor=None, scheduler=None, batch_size=None,
          svg: bool | None = None) -> Probe | None:
    """The run key of ``doe run study``, or None when only the full path can tell (see the module docstring).

    None for a study given as a :class:`doe.study.Study`, a dict or text, a
    file that cannot be read or parsed (the full path says why), a model that
    is not one of this package's, or ``workers < 1`` (the full path refuses it).
    """
    if not isinstance(study, (str, os.PathLike)) or (workers is not None and workers < 1):
        return None
    if isinstance(study, str) and ("\n" in study or study.lstrip().startswith("[")):
        return None  # study text (doe.study.load_study reads it as such)
    path = Path(study)
    try:
        text = path.read_bytes()
        raw = tomllib.loads(text.decode("utf-8"))
        st = raw["study"]
        from sim_backend.registry import BACKENDS, DEFAULT_MODEL

        model = st.get("model", DEFAULT_MODEL)
        target = BACKENDS[model]
        folder = Path(out) if out is not None else Path(st.get("output", f"reports/{st['name']}"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, KeyError, TypeError, AttributeError):
        return None
    if not target.startswith("sim_backend."):
        return None  # a model of another package: its code is not in code_version()
    options = {"workers": workers, "executor": executor, "scheduler": scheduler, "batch_size": batch_size}
    if svg is not None:  # a run asked for SVGs (or not) on its command line is not the study's default run
        options["svg"] = bool(svg)
    key = content_key("rerun", _RECORD_VERSION, str(path), text, code_version(), _versions(), model, target,
                      options, cores())
    return Probe(path, text, folder, key)


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in DISTRIBUTIONS:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def _recorded_names(folder: Path) -> list[str]:
    """Every file of ``folder`` a run record covers, sorted (relative, ``/``-separated)."""
    names = []
    for root, dirs, files in os.walk(folder):
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        rel_root = Path(root).relative_to(folder)
        for f in files:
            if f.startswith("."):
                continue
            rel = (rel_root / f).as_posix()
            if rel in _NOT_RECORDED or rel.startswith(_STORE_PREFIX):
                continue
            names.append(rel)
    return sorted(names)


def _sha256(p: Path) -> str:
    with open(p, "rb") as fh:
        return hashlib.file_digest(fh, "sha256").hexdigest()


def record(pr: Probe | None, man: Manifest, counts: dict, workspace_key: str | None,
           answer: dict | None = None) -> bool:
    """Store the run record of the complete run ``pr`` in ``man`` (saved); False when none is kept.

    Called by :func:`doe.pipeline.run_study` at the very end of a complete run,
    the folder still locked. Nothing is recorded when the study file changed
    during the run (its outputs may be of either version) or for a Dask
    executor (the cluster, not this machine, sets the worker count).
    """
    if pr is None or counts.get("executor") != "local":
        return False
    try:
        if pr.path.read_bytes() != pr.text:
            return False
        files = {n: [(pr.out / n).stat().st_size, _sha256(pr.out / n)] for n in _recorded_names(pr.out)}
    except OSError:
        return False
    summary = {k: counts[k] for k in ("runs_total", "runs_failed", "workers", "executor", "seed", "study_hash")}
    man.set_run({"version": _RECORD_VERSION, "key": pr.key, "files": files, "summary": summary,
                 "workspace_key": workspace_key, "answer": answer})
    man.save()
    return True


def _as_recorded(folder: Path, rec: dict) -> bool:
    files = rec.get("files")
    if not isinstance(files, dict) or sorted(files) != _recorded_names(folder):
        return False
    try:
        # sizes first: a changed file usually shows without reading it
        if any(not isinstance(v, list) or len(v) != 2 or (folder / n).stat().st_size != v[0]
               for n, v in files.items()):
            return False
        return all(_sha256(folder / n) == v[1] for n, v in files.items())
    except OSError:
        return False


def reuse(pr: Probe, t_start: float) -> RunSummary | None:
    """Answer ``doe run`` from the run record if the folder is as the last complete run left it, else None.

    Takes the folder's lock (None when another run holds it: the full path
    reports that, in its usual order of checks), writes
    ``timings.json`` (phase ``reuse``, nothing simulated) and records it in
    the manifest, the run record kept.
    """
    folder = pr.out
    if not (folder / MANIFEST_NAME).is_file() or not (folder / "runs.sqlite").is_file():
        return None
    from doe.folder.atomic import find_link, guard_folder

    if find_link(folder) is not None:
        return None  # the full path refuses the link in one line
    guard_folder(folder)
    from doe.errors import StoreError
    from doe.folder.store import FolderLock

    lock = FolderLock(folder, create=False)
    try:
        lock.acquire()
    except StoreError:
        return None  # a run holds the folder: the full path says so, after checking the study as ever
    try:
        t = time.perf_counter()
        man = Manifest(folder)
        rec = man.run_record
        if (rec is None or rec.get("version") != _RECORD_VERSION or rec.get("key") != pr.key
                or not isinstance(rec.get("summary"), dict) or not _as_recorded(folder, rec)):
            return None
        summary = rec["summary"]
        clock = Timings(t_start, phases={"import": t - t_start, "reuse": time.perf_counter() - t},
                        notes=["nothing to do: the study, the code and the library versions are those of "
                               "the last complete run, and every file is as it left it (manifest.json)"],
                        counts={"runs_total": summary["runs_total"], "runs_simulated": 0, "steps_simulated": 0,
                                "runs_failed": summary["runs_failed"], "workers": summary["workers"],
                                "executor": summary["executor"], "seed": summary["seed"],
                                "study_hash": summary["study_hash"]})
        timings = clock.write(folder)
        man.study = summary["study_hash"]
        man.record("timings.json", summary["study_hash"])
        man.set_run(rec)
        man.save()
    finally:
        lock.release()
    answer = rec.get("answer")
    return RunSummary(folder, summary["runs_total"], 0, list(summary["runs_failed"]), clock.to_dict(),
                      [timings], None, None, clock, None, rec.get("workspace_key"),
                      answer if isinstance(answer, dict) else None)
