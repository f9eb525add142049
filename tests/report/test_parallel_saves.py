"""Figures saved in worker processes are the files saved in this one, and the report is the same."""

import hashlib

import numpy as np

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
    png_here = save(_figure(), tmp_path / "here", "f")
    with parallel_saves(workers=2):
        fut = save_async(_figure(), tmp_path / "pool", "f")
        png_pool = fut.result()
    assert png_pool == png_here
    assert _digest(tmp_path / "here", "f") == _digest(tmp_path / "pool", "f")


def test_svg_is_reproducible(tmp_path):
    # no date and fixed element ids: the same figure gives the same SVG (content keys rely on it)
    save(_figure(), tmp_path / "a", "f")
    save(_figure(), tmp_path / "b", "f")
    assert _digest(tmp_path / "a", "f") == _digest(tmp_path / "b", "f")


def test_report_built_in_parallel_embeds_the_figure_files(ccd_report):
    import base64
    import re

    folder, html_path = ccd_report
    found = re.findall(r'<figure id="fig-([\w.-]+)"><img alt="[^"]*" src="data:image/png;base64,([^"]+)"',
                       html_path.read_text())
    assert len(found) >= 5
    for name, b64 in found:
        assert base64.b64decode(b64) == (folder / "figures" / f"{name}.png").read_bytes()
