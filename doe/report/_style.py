"""Figure conventions shared by every report figure.

Figures are plain :class:`matplotlib.figure.Figure` objects drawn on an Agg
canvas: no pyplot, so nothing here touches matplotlib's global figure manager
and the library stays usable from any backend or thread.

Saving is most of a report's time, so it can run in worker processes while the
caller draws the next figure: inside ``with parallel_saves():`` every
:func:`save_async` pickles the figure to a pool of forked processes (one per
core, or ``$HOBM_DOE_FIGURE_WORKERS``) that lay it out once, write the PNG (and the SVG, when asked) and hand
back the PNG bytes. Outside it (or where ``fork`` is not available) :func:`save_async` saves
in the calling process. The files are the same either way.
"""

from __future__ import annotations

import contextlib
import contextvars
import io
import os
import pickle
import weakref
from concurrent.futures import Future
from pathlib import Path

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from doe.execution import figure_workers
from surrogate.units import display_unit

#: A4 text width is about 6.3 in; figures are drawn at that width so that their
#: 8-9 pt lettering stays readable when printed.
A4_WIDTH_IN = 6.5

#: rc settings applied only while a report figure is drawn (rc_context restores them).
RC = {
    "font.size": 9,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "lines.linewidth": 1.4,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "svg.fonttype": "none",
    "svg.hashsalt": "hobm-doe",  # the SVG's element ids (uuid-salted by default): same figure, same file
    # text is drawn as given: a "$" in a unit or a name from a study never starts
    # mathtext (which could fail to parse); a figure that wants mathtext asks for it
    # per text (parse_math=True)
    "text.parse_math": False,
    "savefig.dpi": 150,
    "hatch.color": "0.25",
    "hatch.linewidth": 0.6,
}

#: colour of the analysis target (e.g. 120 N) wherever it is drawn
TARGET_COLOR = "#c0392b"
#: fill of infeasible regions (response above the target)
INFEASIBLE_COLOR = "0.55"


@contextlib.contextmanager
def style():
    """Apply the report's rc settings for the duration of a ``with`` block."""
    with matplotlib.rc_context(RC):
        yield


def new_figure(width: float = A4_WIDTH_IN, height: float = 4.0) -> Figure:
    """A figure on an Agg canvas with constrained layout, size in inches."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


#: callables ``hook(fig, name)`` that :func:`save` calls on every figure before writing it
#: (the report tests check each figure with :func:`doe.report.figcheck.clipped_texts`)
SAVE_HOOKS: list = []


def save(fig: Figure, folder: Path, name: str, hooks: bool = True, svg: bool = False) -> bytes:
    """Write ``folder/name.png`` (and ``folder/name.svg`` if ``svg``); return the PNG bytes.

    The PNG bytes are what the HTML report embeds, so the file on disk and the
    picture in the report are the same rendering; the SVG is written only on
    request (``[report] svg``, ``--svg``). Each of :data:`SAVE_HOOKS` sees the
    figure first. The layout (constrained layout, the costliest part of a save)
    is solved once, for the PNG, and kept for the SVG, so a figure's SVG is the
    same whether or not it is drawn with its PNG. The SVG carries no date, so
    the same figure gives the same files. A PNG already on disk with the same
    bytes is left as it is (a figure drawn again only for its SVG).
    """
    from doe.folder.atomic import safe_child, write_bytes_atomic

    if not isinstance(fig.canvas, FigureCanvasAgg):  # an unpickled figure has a bare canvas
        FigureCanvasAgg(fig)
    if hooks:
        _run_hooks(fig, name)
    buf = io.BytesIO()
    with style():
        fig.savefig(buf, format="png", dpi=RC["savefig.dpi"])
        png = buf.getvalue()
        if svg:
            out_svg = io.BytesIO()
            fig.set_layout_engine("none")  # keep the positions the PNG's draw solved
            fig.savefig(out_svg, format="svg", metadata={"Date": None})
    # the name may come from user text (factor names): one safe file name inside `folder`
    png_path = safe_child(folder, name, ".png")
    if not _same_bytes(png_path, png):
        write_bytes_atomic(png_path, png)
    if svg:
        write_bytes_atomic(safe_child(folder, name, ".svg"), out_svg.getvalue())
    return png


def _same_bytes(path: Path, data: bytes) -> bool:
    """Whether ``path`` is a regular file holding exactly ``data`` (a link or a changed file is not)."""
    try:
        if path.is_symlink() or not path.is_file() or path.stat().st_size != len(data):
            return False
        return path.read_bytes() == data
    except OSError:
        return False


def _run_hooks(fig: Figure, name: str) -> None:
    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    for hook in SAVE_HOOKS:
        hook(fig, name)


def _save_pickled(data: bytes, folder: str, name: str, svg: bool = False) -> bytes:
    """:func:`save` of a pickled figure (what a worker process runs; the hooks ran in the parent)."""
    return save(pickle.loads(data), Path(folder), name, hooks=False, svg=svg)


def _rekey_transform_parents(self, state: dict) -> None:
    """``TransformNode.__setstate__`` that keys each parent by its ``id`` in this process.

    Matplotlib (3.11) registers a transform's parents, to invalidate them when it
    changes, in a dict keyed by ``id(parent)``; its ``__setstate__`` keeps the
    keys of the process that pickled the figure. In the worker those stale
    numbers can equal the id of a node created later (a tick's label offset,
    made at the first draw): the new registration overwrites the unpickled
    parent's, which then misses the invalidation when the SVG is drawn at 72 dpi
    after the PNG at 150. Seen as tick labels of a figure's SVG shifted by
    7 pt x (150/72 - 1) in about one report in three, depending on the memory
    layout. Here each parent is keyed by its own id, and a dead parent's
    callback removes its entry from this dict (matplotlib's binds the old one).
    """
    self.__dict__ = state
    parents: dict = {}
    for node in state["_parents"].values():
        if node is not None:
            parents[id(node)] = weakref.ref(node, lambda _, pop=parents.pop, k=id(node): pop(k, None))
    self._parents = parents


def _worker_start() -> None:
    """Initializer of a figure worker: its own file offsets, transforms unpickled keyed right."""
    from matplotlib.transforms import TransformNode

    TransformNode.__setstate__ = _rekey_transform_parents
    _own_file_offsets()


def _own_file_offsets() -> None:
    """Give this freshly forked worker its own offset in every read-only file it inherited.

    A forked child shares each open file description, and so its file offset,
    with its parent and its siblings. Matplotlib clears its main font cache at a
    fork, but its mathtext caches keep FT2Font objects, which read their font
    file by ``seek`` then ``read``: two workers drawing text at once then read
    each other's glyphs, and a figure's bytes depend on the timing (seen as
    stray glyph fragments and a shifted axis label, a few figures in a hundred).
    Each such descriptor is re-opened in place (same number, same file, a
    description of the child's own); the mathtext caches are emptied too, so
    fonts are loaded afresh here. Linux only (``/proc/self/fd``); elsewhere the
    caches are still emptied.
    """
    import gc

    from matplotlib import mathtext

    mathtext.MathTextParser._parse_cached.cache_clear()
    gc.collect()  # the dropped font objects close their files now, not at some later collection
    fd_dir = Path("/proc/self/fd")
    if not fd_dir.is_dir():
        return
    import fcntl
    import stat

    for entry in list(fd_dir.iterdir()):
        try:
            fd = int(entry.name)
            target = os.readlink(entry)
            st = os.fstat(fd)
            if not stat.S_ISREG(st.st_mode) or fcntl.fcntl(fd, fcntl.F_GETFL) & os.O_ACCMODE != os.O_RDONLY:
                continue
            same = os.stat(target)
            if (same.st_dev, same.st_ino) != (st.st_dev, st.st_ino):
                continue  # replaced on disk since: leave it
            new = os.open(target, os.O_RDONLY | os.O_CLOEXEC)
        except (OSError, ValueError):
            continue
        try:
            os.dup2(new, fd, inheritable=False)
        finally:
            os.close(new)


_POOL: contextvars.ContextVar = contextvars.ContextVar("hobm_doe_figure_pool", default=None)


@contextlib.contextmanager
def parallel_saves(workers: int | None = None):
    """Save figures in ``workers`` forked processes (default: :func:`figure_workers`) inside the block.

    Leaving the block waits for every save. Without ``fork`` (not POSIX) or with
    one worker, figures are saved in this process.
    """
    import multiprocessing

    n = figure_workers() if workers is None else int(workers)
    if n < 2 or "fork" not in multiprocessing.get_all_start_methods() or _POOL.get() is not None:
        yield
        return
    from concurrent.futures import ProcessPoolExecutor

    pool = ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("fork"),
                               initializer=_worker_start)
    token = _POOL.set(pool)
    try:
        yield
    finally:
        _POOL.reset(token)
        pool.shutdown(wait=True)


def save_async(fig: Figure, folder: Path, name: str, svg: bool = False) -> Future:
    """:func:`save` in a worker of :func:`parallel_saves` if one is open; a future of the PNG bytes."""
    pool = _POOL.get()
    if pool is not None:
        _run_hooks(fig, name)  # in this process, where the hooks' owners can see what they found
        try:
            data = pickle.dumps(fig, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception:  # noqa: BLE001 - an artist that cannot be pickled: save it here
            data = None
        if data is not None:
            return pool.submit(_save_pickled, data, str(folder), name, svg)
        done: Future = Future()
        done.set_result(save(fig, Path(folder), name, hooks=False, svg=svg))
        return done
    done = Future()
    done.set_result(save(fig, Path(folder), name, svg=svg))
    return done


def unit_label(name: str, unit: str | None) -> str:
    """Axis label ``name [unit]`` (no brackets for dimensionless or unknown units).

    ``name`` is shown by its display name (:func:`doe.report.labels.display`).
    """
    from doe.report.labels import display

    pretty = display(name)
    if unit and unit not in ("-", "1", ""):
        return f"{pretty} [{pretty_unit(unit)}]"
    return pretty


#: ``N*m`` -> ``N·m``, ``m/s^2`` -> ``m/s²``: the terminal's and the notebook's spelling too
pretty_unit = display_unit


def quantity(name: str, value: float, unit: str | None = "") -> str:
    """``name = value unit`` for labels, 4 significant digits, display units."""
    from doe.report.labels import display

    u = pretty_unit(unit) if unit and unit not in ("-", "1") else ""
    return f"{display(name)} = {value:.4g} {u}".strip()
