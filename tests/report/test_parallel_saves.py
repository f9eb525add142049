"""Figures saved in worker processes are the files saved in this one, and the report is the same."""

import hashlib

import numpy as np
import pytest

from doe.report._style import new_figure, parallel_saves, save, save_async, style


def _figure():
    with style():
        fig = new_figure(height=3.0)
        ax = fig.subplots()
        x = np.linspace(0, 1, 30)
        cs = ax.contourf(x, x, np.add.outer(x, x), levels=[0.5, 1.0], hatches=["//"], colors="none")
        ax.clabel(ax.contour(x, x, np.add.outer(x, x), levels=[1.0]), fmt="%g N")
        ax.set_xlabel("friction [N·s/m]")
        fig.colorbar(cs, ax=ax)
    return fig


def _digest(folder, name):
    return {ext: hashlib.sha256((folder / f"{name}.{ext}").read_bytes()).hexdigest() for ext in ("png", "svg")}


def test_worker_saves_write_the_same_png_and_svg(tmp_path):
    png_here = save(_figure(), tmp_path / "here", "f", svg=True)
    with parallel_saves(workers=2):
        fut = save_async(_figure(), tmp_path / "pool", "f", svg=True)
        png_pool = fut.result()
    assert png_pool == png_here
    assert _digest(tmp_path / "here", "f") == _digest(tmp_path / "pool", "f")


def test_a_png_alone_is_the_png_drawn_with_its_svg(tmp_path):
    # the SVG is on request: without it no .svg is written, and the PNG is the same bytes either way
    png_alone = save(_figure(), tmp_path / "alone", "f")
    with parallel_saves(workers=2):
        png_pool = save_async(_figure(), tmp_path / "pool", "f").result()
    png_both = save(_figure(), tmp_path / "both", "f", svg=True)
    assert png_alone == png_pool == png_both
    assert sorted(p.name for p in (tmp_path / "alone").iterdir()) == ["f.png"]
    assert sorted(p.name for p in (tmp_path / "pool").iterdir()) == ["f.png"]
    assert (tmp_path / "alone" / "f.png").read_bytes() == png_both


def test_svg_is_reproducible(tmp_path):
    # no date and fixed element ids: the same figure gives the same SVG (content keys rely on it)
    save(_figure(), tmp_path / "a", "f", svg=True)
    save(_figure(), tmp_path / "b", "f", svg=True)
    assert _digest(tmp_path / "a", "f") == _digest(tmp_path / "b", "f")


def _report_files(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.suffix in (".png", ".svg")}


def test_a_report_saved_by_a_pool_is_the_report_saved_in_process(tmp_path, monkeypatch, ccd_report):
    """``doe``'s default (a process per core) writes the files and page the suite's one process does.

    ``ccd_report`` is the same folder reported with SVGs in this process (the suite sets
    HOBM_DOE_FIGURE_WORKERS=1, tests/conftest.py).
    """
    import base64
    import os
    import re

    from doe.report import build_report
    from report_folders import fit_surrogate, make_ccd_folder

    assert os.environ["HOBM_DOE_FIGURE_WORKERS"] == "1"
    monkeypatch.setenv("HOBM_DOE_FIGURE_WORKERS", "2")
    folder = make_ccd_folder(tmp_path / "ccd")
    fit_surrogate(folder)
    html = build_report(folder, svg=True).read_text()
    found = re.findall(r'<figure id="fig-([\w.-]+)"><img alt="[^"]*" src="data:image/png;base64,([^"]+)"', html)
    assert len(found) >= 5
    for name, b64 in found:  # the page embeds the very bytes of each file
        assert base64.b64decode(b64) == (folder / "figures" / f"{name}.png").read_bytes()
    in_process, in_html = ccd_report
    assert _report_files(folder) == _report_files(in_process)
    assert found == re.findall(r'<figure id="fig-([\w.-]+)"><img alt="[^"]*" src="data:image/png;base64,([^"]+)"',
                               in_html.read_text())


@pytest.mark.parametrize("value", ["0", "-1", "two", "1.5", "\u0663"])
def test_a_malformed_figure_worker_count_is_one_line_before_anything_runs(tmp_path, monkeypatch, capsys, value):
    from doe.cli import main

    monkeypatch.setenv("HOBM_DOE_FIGURE_WORKERS", value)
    assert main(["report", str(tmp_path / "missing")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "HOBM_DOE_FIGURE_WORKERS" in err and "whole number >= 1" in err
    assert not (tmp_path / "missing").exists()


@pytest.mark.parametrize("call", ["run_study", "build_report"])
def test_the_python_api_refuses_a_malformed_count_before_it_simulates_or_writes(tmp_path, monkeypatch, write_study,
                                                                                fake_model,
                                                                                call):
    from doe.errors import HobmError

    study = write_study()
    out = tmp_path / "out"
    if call == "build_report":
        from doe.pipeline import run_study

        run_study(study, out=out, report=False)
        before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    monkeypatch.setenv("HOBM_DOE_FIGURE_WORKERS", "two")
    with pytest.raises(HobmError, match="HOBM_DOE_FIGURE_WORKERS.*whole number >= 1"):
        if call == "run_study":
            from doe.pipeline import run_study

            run_study(study, out=out)
        else:
            from doe.report import build_report

            build_report(out)
    if call == "run_study":
        assert not out.exists()  # nothing simulated, no folder made
    else:
        assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


def _font_fds() -> list[int]:
    import os

    out = []
    for name in os.listdir("/proc/self/fd"):
        try:
            if os.readlink(f"/proc/self/fd/{name}").endswith((".ttf", ".otf")):
                out.append(int(name))
        except OSError:
            continue
    return out


def _move_offsets(fds: list[int]) -> list[int]:
    """In a worker: seek each of ``fds`` to a mark; return the ones that are open here."""
    import os

    moved = []
    for fd in fds:
        try:
            os.lseek(fd, 4321, os.SEEK_SET)
            moved.append(fd)
        except OSError:
            continue
    return moved


def test_a_worker_never_shares_a_font_files_offset_with_this_process(tmp_path):
    """The cause of figure bytes that depended on timing: a forked worker shares each open file
    description (and its offset) with its parent and siblings; matplotlib's mathtext caches keep
    fonts open across the fork, which read their glyphs by seek-then-read. Two workers drawing at
    once read each other's glyphs. Here: once this process has drawn mathtext, a worker that moves
    the offsets of the font files it holds leaves this process's offsets where they were."""
    import os
    import sys

    import pytest

    from doe.report import _style

    if not os.path.isdir("/proc/self/fd") or sys.platform != "linux":
        pytest.skip("needs /proc/self/fd")
    fig = _figure()
    fig.text(0.1, 0.1, r"$\mathdefault{10^{2}}\ \alpha_{x}$", parse_math=True)
    save(fig, tmp_path, "f")
    fds = _font_fds()
    assert fds, "drawing mathtext keeps font files open (the precondition of this test)"
    before = {fd: os.lseek(fd, 0, os.SEEK_CUR) for fd in fds}
    with parallel_saves(workers=2):
        moved = _style._POOL.get().submit(_move_offsets, fds).result()
    after = {fd: os.lseek(fd, 0, os.SEEK_CUR) for fd in fds}
    assert after == before, f"a worker moved this process's font file offsets (fds {moved})"


def _stale_parent_keys(data: bytes) -> tuple[int, int]:
    """Unpickle a figure; (transform nodes with parents, parents registered under another id)."""
    import gc
    import pickle

    from matplotlib.transforms import TransformNode

    fig = pickle.loads(data)
    nodes = []
    seen, todo = set(), [fig]
    while todo:  # every object reachable from the figure
        o = todo.pop()
        if id(o) in seen or isinstance(o, (str, bytes, int, float, type(None))):
            continue
        seen.add(id(o))
        if isinstance(o, TransformNode):
            nodes.append(o)
        todo.extend(gc.get_referents(o))
    stale = sum(1 for n in nodes for k, ref in n._parents.items() if ref() is not None and k != id(ref()))
    return sum(1 for n in nodes if n._parents), stale


def test_a_worker_registers_each_unpickled_transform_under_its_own_id():
    """The cause of SVGs whose tick labels moved by 7 pt x (150/72 - 1), one report in three:
    matplotlib keys the parents a transform invalidates by their ``id``, and unpickling keeps the
    pickling process's numbers. A node made in the worker whose id equals a stale key overwrites
    that registration, and the parent then keeps its 150-dpi offset in the 72-dpi SVG. In a worker
    every unpickled transform's parents are keyed by their own ids; unpickled as matplotlib does it
    (here, where the pickled originals are still alive) they are not."""
    import pickle

    from doe.report import _style

    fig = _figure()
    fig.subplots(1, 2)
    data = pickle.dumps(fig, protocol=pickle.HIGHEST_PROTOCOL)
    nodes, stale_here = _stale_parent_keys(data)
    assert nodes > 0 and stale_here > 0  # the premise: matplotlib's own unpickling keeps old ids
    with parallel_saves(workers=2):
        nodes_there, stale_there = _style._POOL.get().submit(_stale_parent_keys, data).result()
    assert nodes_there == nodes and stale_there == 0
