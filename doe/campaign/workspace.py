"""The workspace analysis of a model's task (paper §3), its cache, and ``workspace/workspace.json``.

The analysis (margins along the path, the maps' grids, the best column
placement) depends only on the task's geometry (the HOBM, the LWR, the path),
the thresholds, the placement's objective and seed, and the code. It is cached
in the user's cache folder (:mod:`doe.folder.cache`: ``workspace/<key>/``, the
key :func:`cache_key` of all of those), so that every results folder and every
study of the same geometry reuses one computation. An entry holds every
number of the analysis as computed (arrays by their bytes, scalars by their
type), so a folder's files are the same bytes whether the entry was used or
not; an entry that does not verify is computed again and rewritten.
"""

from __future__ import annotations

import dataclasses
import io
from pathlib import Path

from doe.folder.atomic import write_json

#: the kind of the cache's workspace entries (their folder under the cache root)
CACHE_KIND = "workspace"
#: the kind of the path's own margins (what every command's path check computes)
MARGINS_KIND = "margins"
#: bump when what an entry holds changes (the code's version is in the key too)
CACHE_VERSION = 1


def analyse_workspace(task, **options):
    """:func:`sim_backend.workspace.analyse_workspace`, from the user's cache when it holds this geometry.

    The options are :func:`sim_backend.workspace.analyse_workspace`'s; see
    :func:`analyse_workspace_cached`.
    """
    return analyse_workspace_cached(task, **options)[0]


def analyse_workspace_cached(task, *, hobm_min_margin: float | None = None, lwr_min_margin: float | None = None,
                             objective: str = "margin", seed: int = 0, margins=None, progress=None):
    """The workspace analysis of ``task`` and whether it came from the cache.

    On a hit nothing is computed (``margins`` is not needed); on a miss the
    analysis is computed (with ``margins``, the path's margins under these
    thresholds if the caller has them) and written to the cache, when the cache
    is on (:func:`doe.folder.cache.cache_root`).

    Returns
    -------
    (sim_backend.workspace.WorkspaceAnalysis, bool)
    """
    from sim_backend.workspace import analyse_workspace as analyse

    key = cache_key(task, seed=seed, hobm_min_margin=hobm_min_margin, lwr_min_margin=lwr_min_margin,
                    objective=objective)
    hit = _read(task, key)
    if hit is not None:
        if progress is not None:  # one step, told from its start as a computed analysis is
            progress(0, 1)
            progress(1, 1)
        return hit, True
    analysis = analyse(task, hobm_min_margin=hobm_min_margin, lwr_min_margin=lwr_min_margin, objective=objective,
                       seed=seed, margins=margins, progress=progress)
    _write(analysis, key)
    return analysis, False


def cached_margins(task, seed: int = 0):
    """The path's margins under the default thresholds from the cache's entry of ``doe run``'s analysis, or None.

    What :func:`sim_backend.workspace.check_task` computes first (the path's
    inverse kinematics, most of the analysis' time); the caller still refuses a
    path they flag.
    """
    hit = _read(task, cache_key(task, seed=seed))
    return None if hit is None else hit.margins


def cache_key(task, *, seed: int = 0, hobm_min_margin: float | None = None, lwr_min_margin: float | None = None,
              objective: str = "margin") -> str:
    """The key of ``task``'s analysis in the cache: its geometry, the thresholds, objective, seed and the code.

    The task is keyed as parsed (:class:`sim_backend.workspace.CooperativeTask`),
    its path by the bytes of its arrays; what the study calls it, its factors and
    its design do not enter.
    """
    from doe.folder.keys import code_version, content_key
    from sim_backend.workspace import HOBM_MIN_MARGIN, LWR_MIN_MARGIN

    geometry = _geometry(task)
    hmin = HOBM_MIN_MARGIN if hobm_min_margin is None else hobm_min_margin
    lmin = LWR_MIN_MARGIN if lwr_min_margin is None else lwr_min_margin
    return content_key("workspace-cache", CACHE_VERSION, geometry, float(hmin), float(lmin), str(objective),
                       int(seed), code_version())


def _geometry(task) -> dict:
    """The task as parsed, every field of its machines and its path, whatever the model calls them."""
    from sim_backend.workspace import CooperativeTask

    t = CooperativeTask.from_dict(task)
    return {"hobm": _plain(dataclasses.asdict(t.hobm)),
            "lwr": None if t.lwr is None else _plain(dataclasses.asdict(t.lwr)),
            "t": t.t, "xyz": t.xyz}


def checked_margins(task, seed: int = 0):
    """The path's margins under the default thresholds, refusing a path they flag (``check_task``), cached.

    From ``doe run``'s analysis entry of this geometry, else from the path's own
    entry (written by any command that checked the path: ``doe design`` too), else
    computed by :func:`sim_backend.workspace.check_task` (which raises on a flagged
    path; only margins that pass are kept).
    """
    from sim_backend.workspace import check_task

    margins = cached_margins(task, seed)
    if margins is None or not margins.ok:
        margins = _read_margins(margins_key(task))
    if margins is None or not margins.ok:
        margins = check_task(task)
        _write_margins(margins, margins_key(task))
    return margins


def margins_key(task) -> str:
    """The key of the path's margins in the cache: its geometry, the default thresholds and the code."""
    from doe.folder.keys import code_version, content_key
    from sim_backend.workspace import HOBM_MIN_MARGIN, LWR_MIN_MARGIN

    return content_key("margins-cache", CACHE_VERSION, _geometry(task), float(HOBM_MIN_MARGIN),
                       float(LWR_MIN_MARGIN), code_version())


def _write_margins(margins, key: str) -> None:
    _put(MARGINS_KIND, key, lambda arrays: {"margins": _fields(margins, "margins", arrays)})


def _read_margins(key: str):
    got = _get(MARGINS_KIND, key)
    if got is None:
        return None
    from sim_backend.workspace import TaskMargins

    meta, arrays = got
    try:
        return TaskMargins(**{k: _decode(v, arrays) for k, v in meta["margins"].items()})
    except Exception:  # noqa: BLE001 - an entry this code cannot read is computed again, never trusted
        return None


def _put(kind: str, key: str, meta_of) -> None:
    """Write entry ``kind/key``: ``meta_of(arrays)`` gives its scalars and fills ``arrays`` (data.npz)."""
    import numpy as np

    from doe.folder.cache import write_entry

    arrays: dict = {}
    try:
        meta = meta_of(arrays)
    except TypeError:
        return  # a field of a kind the entry cannot hold: computed every time, never half kept
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    write_entry(kind, key, meta, buf.getvalue())


def _get(kind: str, key: str):
    """Entry ``kind/key`` as (scalars, arrays), or None (no entry, cache off, or one that does not verify)."""
    import numpy as np

    from doe.folder.cache import read_entry

    found = read_entry(kind, key)
    if found is None:
        return None
    meta, data = found
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            return meta, {k: z[k] for k in z.files}
    except Exception:  # noqa: BLE001 - data this code cannot read is computed again, never trusted
        return None


def _plain(value):
    """Tuples as lists, recursively: the form content_key hashes a parsed spec's fields in."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    return value


# -- an entry: every field of the analysis, arrays in data.npz, scalars typed in entry.json ----------------

def _encode(value, name: str, arrays: dict):
    import numpy as np

    from sim_backend.workspace import Segment

    if isinstance(value, np.ndarray):
        arrays[name] = value
        return {"array": name}
    if isinstance(value, np.generic):  # a numpy scalar keeps its type
        return {"scalar": value.dtype.str, "value": value.item()}
    if isinstance(value, Segment):
        return {"segment": {f.name: _encode(getattr(value, f.name), f"{name}.{f.name}", arrays)
                            for f in dataclasses.fields(value)}}
    if isinstance(value, tuple):
        return {"tuple": [_encode(v, f"{name}.{i}", arrays) for i, v in enumerate(value)]}
    if value is None or type(value) in (bool, int, float, str):
        return {"value": value}
    raise TypeError(f"{name}: {type(value).__name__} is not kept in the cache")


def _decode(doc, arrays: dict):
    import numpy as np

    from sim_backend.workspace import Segment

    if "array" in doc:
        return arrays[doc["array"]]
    if "scalar" in doc:
        return np.dtype(doc["scalar"]).type(doc["value"])
    if "segment" in doc:
        return Segment(**{k: _decode(v, arrays) for k, v in doc["segment"].items()})
    if "tuple" in doc:
        return tuple(_decode(v, arrays) for v in doc["tuple"])
    return doc["value"]


def _fields(obj, name: str, arrays: dict, skip=()) -> dict:
    return {f.name: _encode(getattr(obj, f.name), f"{name}.{f.name}", arrays)
            for f in dataclasses.fields(obj) if f.name not in skip}


def _write(analysis, key: str) -> None:
    _put(CACHE_KIND, key, lambda arrays: {
        "margins": _fields(analysis.margins, "margins", arrays),
        "maps": _fields(analysis.maps, "maps", arrays, skip=("task",)),
        "placement": _fields(analysis.placement, "placement", arrays),
        "hobm_threshold": _encode(analysis.hobm_threshold, "hobm_threshold", arrays),
        "lwr_threshold": _encode(analysis.lwr_threshold, "lwr_threshold", arrays)})


def _read(task, key: str):
    """The analysis of entry ``key`` for ``task``, or None (no entry, cache off, or an entry that does not verify)."""
    got = _get(CACHE_KIND, key)
    if got is None:
        return None
    from sim_backend.workspace import ColumnPlacement, CooperativeTask, TaskMargins, WorkspaceAnalysis, WorkspaceMaps

    meta, arrays = got
    try:
        t = CooperativeTask.from_dict(task)
        margins = TaskMargins(**{k: _decode(v, arrays) for k, v in meta["margins"].items()})
        maps = WorkspaceMaps(task=t, **{k: _decode(v, arrays) for k, v in meta["maps"].items()})
        placement = ColumnPlacement(**{k: _decode(v, arrays) for k, v in meta["placement"].items()})
        return WorkspaceAnalysis(t, margins, maps, placement, _decode(meta["hobm_threshold"], arrays),
                                 _decode(meta["lwr_threshold"], arrays))
    except Exception:  # noqa: BLE001 - an entry this code cannot read is computed again, never trusted
        return None


def write_workspace_json(analysis, folder) -> Path:
    """Write ``folder/workspace.json`` (the analysis' summary; docs/outputs.md)."""
    folder = Path(folder)
    return write_json(analysis.summary(), folder / "workspace.json")


#: the kind of the drawn maps' entries: the PNG (and SVG) files of one analysis, drawn by this code
MAPS_KIND = "workspace-maps"


def maps_key(analysis_key: str, svg: bool) -> str:
    """The cache key of the maps drawn from the analysis of ``analysis_key`` (:func:`cache_key`).

    The drawing code is in :func:`doe.folder.keys.code_version`; matplotlib, which
    renders them (with the fonts it bundles), by its version.
    """
    from importlib.metadata import version

    from doe.folder.keys import code_version, content_key

    return content_key("workspace-maps", CACHE_VERSION, analysis_key, bool(svg), code_version(),
                       version("matplotlib"))


def _plain_file_name(name) -> bool:
    # an entry names files inside the maps' folder only: no path, no "..", nothing hidden
    return isinstance(name, str) and bool(name) and Path(name).name == name and not name.startswith(".")


def cached_maps(key: str, folder: Path, draw) -> tuple[list[Path], bool]:
    """The maps of entry ``key`` written into ``folder``, or ``draw()``'s (then stored); whether they were cached.

    ``draw()`` draws the maps into ``folder`` and returns their paths. An entry holds
    every file's bytes; on reuse they are verified (:func:`doe.folder.cache.read_entry`)
    and written as drawn, so a folder's maps are the same bytes either way.
    """
    from doe.folder.atomic import write_bytes_atomic
    from doe.folder.cache import read_entry, write_entry

    folder = Path(folder)
    hit = read_entry(MAPS_KIND, key)
    if hit is not None:
        meta, data = hit
        files = meta.get("files") if isinstance(meta, dict) else None
        if (isinstance(files, list) and all(isinstance(f, list) and len(f) == 2 and _plain_file_name(f[0])
                                            and isinstance(f[1], int) and f[1] >= 0 for f in files)
                and sum(f[1] for f in files) == len(data)):
            out, at = [], 0
            for name, size in files:
                out.append(write_bytes_atomic(folder / name, data[at:at + size]))
                at += size
            return out, True
    paths = [Path(p) for p in draw()]
    try:
        blobs = [p.read_bytes() for p in paths]
    except OSError:
        return paths, False
    if paths and all(p.parent == folder for p in paths):  # (a drawer that drew nothing is not remembered)
        write_entry(MAPS_KIND, key, {"files": [[p.name, len(b)] for p, b in zip(paths, blobs)]}, b"".join(blobs))
    return paths, False


def drawing(draw_maps, analysis, folder: Path, svg: bool):
    """``draw()`` of :func:`cached_maps`: ``draw_maps`` of ``analysis`` into ``folder``.

    A ``draw_maps`` of two arguments draws the PNGs only; the SVGs are asked for by keyword.
    """
    def draw():
        return draw_maps(analysis, folder, svg=True) if svg else draw_maps(analysis, folder)

    return draw


def start_cache_warmer(task, *, seed: int, margins, svg: bool, draw_maps):
    """Analyse the workspace and draw its maps into the user's cache in a forked process; the process, or None.

    What the workspace step would compute, started while the campaign fits its
    surrogates, which keep one core busy and leave the other idle: the step then
    joins the process (:func:`join_cache_warmer`) and reads both from the cache,
    the same bytes as drawing them itself (:func:`cached_maps`). Nothing is
    started when the cache is off or already holds both entries. The process
    writes only into the cache folder (the maps are drawn in a temporary folder
    there), and a failure in it only leaves the step to compute what is missing.
    """
    import multiprocessing

    from doe.folder.cache import cache_root, entry_folder

    root = cache_root()
    if root is None or draw_maps is None:
        return None
    key = cache_key(task, seed=seed)
    held = [entry_folder(kind, k) for kind, k in ((CACHE_KIND, key), (MAPS_KIND, maps_key(key, svg)))]
    if all(f is not None and f.is_dir() for f in held):
        return None
    try:
        proc = multiprocessing.get_context("fork").Process(
            target=_warm_cache, args=(task, seed, margins, bool(svg), draw_maps, root), daemon=True)
        proc.start()
    except (OSError, ValueError):  # no fork here, or no process left: the step computes as before
        return None
    return proc


def join_cache_warmer(proc) -> bool:
    """Wait for :func:`start_cache_warmer`'s process; whether it made both entries (False for None)."""
    if proc is None:
        return False
    proc.join()
    return proc.exitcode == 0


def _warm_cache(task, seed, margins, svg, draw_maps, root) -> None:
    import os
    import tempfile

    from doe.execution import FIGURE_WORKERS_VARIABLE

    try:
        # the maps are saved here, on the core the fit leaves idle: no pool of savers of its own
        # (the same bytes for any count of them)
        os.environ[FIGURE_WORKERS_VARIABLE] = "1"
        analysis, _ = analyse_workspace_cached(task, seed=seed, margins=margins)
        root.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix=".maps-", dir=root) as tmp:
            cached_maps(maps_key(cache_key(task, seed=seed), svg), Path(tmp),
                        drawing(draw_maps, analysis, Path(tmp), svg))
    except BaseException:  # noqa: BLE001 - the workspace step computes whatever is missing, and says why
        os._exit(1)
    os._exit(0)
