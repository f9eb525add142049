"""Per-figure reuse: a figure is drawn again exactly when what it is drawn from changes.

A folder with a fitted surface (figures drawn from the tables and surrogates)
and coupled torques (``fig9_torques``, drawn from ``torques.csv`` alone) is
reported twice with one input changed in between. The figures of the changed
input's group are drawn again (their drawing function is called, their files
rewritten with new content); every other figure is not drawn, and its files
keep their bytes and their modification time. The SVG copies are written
only on request (``svg=True``, ``[report] svg``): asked for on a finished
folder they are added without rewriting a PNG, and a report built without the
request removes them.
"""

from __future__ import annotations

import hashlib
import json
import re
import shutil

import numpy as np
import pandas as pd
import pytest

from doe.report import build_report
from report_folders import fit_surrogate, make_ccd_folder


def _torques(folder, amplitude=1.0, n=201):
    t = np.linspace(0.0, 2.0, n)
    shape = amplitude * np.sin(np.pi * t / 2.0)
    cols = {"t": t, **{f"tau{i}": i * shape for i in range(1, 7)},
            **{f"tau{i}_hobm": -3.0 * i * shape for i in range(1, 7)}}
    pd.DataFrame(cols).to_csv(folder / "torques.csv", index=False)


def _state(folder):
    return {p.name: (p.stat().st_mtime_ns, hashlib.sha256(p.read_bytes()).hexdigest())
            for p in sorted((folder / "figures").iterdir())}


def _embedded(folder) -> dict[str, str]:
    html = (folder / "report.html").read_text()
    return dict(re.findall(r'<figure id="fig-([^"]+)"><img alt="[^"]*" src="([^"]+)"', html))


def _count(monkeypatch, module, name, calls):
    real = getattr(module, name)

    def counted(*a, **k):
        calls.append(name)
        return real(*a, **k)

    monkeypatch.setattr(module, name, counted)


def test_a_figure_is_redrawn_when_its_input_changes_and_kept_when_another_does(tmp_path, monkeypatch):
    from doe.report import fig_coupled, fig_diagnostics, fig_surface

    folder = make_ccd_folder(tmp_path / "f")
    fit_surrogate(folder)
    study = json.loads((folder / "study.json").read_text())
    study["study"].pop("model")  # sections by the files present: the surface and the torques
    (folder / "study.json").write_text(json.dumps(study))
    _torques(folder)
    build_report(folder, svg=True)
    s0 = _state(folder)
    assert {"fig9_torques.png", "fig9_torques.svg", "predicted_vs_simulated.png"} <= set(s0)
    assert any(n.startswith("contour_") for n in s0)

    calls: list[str] = []
    _count(monkeypatch, fig_coupled, "fig9", calls)
    _count(monkeypatch, fig_surface, "contour_pair", calls)
    _count(monkeypatch, fig_diagnostics, "predicted_vs_simulated", calls)

    # nothing changed: nothing is drawn, every figure keeps its bytes and time stamp
    build_report(folder, svg=True)
    assert calls == [] and _state(folder) == s0

    # torques.csv changes: fig9 alone is drawn again, with the new torques
    png0 = _embedded(folder)["fig9_torques"]
    _torques(folder, amplitude=2.0)
    build_report(folder, svg=True)
    s1 = _state(folder)
    assert calls == ["fig9"]
    changed = {n for n in s0 if s1[n] != s0[n]}
    assert changed == {"fig9_torques.png", "fig9_torques.svg"}
    assert all(s1[n][1] != s0[n][1] for n in changed)  # new content, not the same bytes again
    assert _embedded(folder)["fig9_torques"] != png0

    # results.csv changes (a table the surface figures are drawn from): they are drawn again, fig9 is kept
    calls.clear()
    res = pd.read_csv(folder / "results.csv")
    done = res.index[res.status == "done"][0]
    res.loc[done, "peak_effort"] += 1.0
    res.to_csv(folder / "results.csv", index=False)
    build_report(folder, svg=True)
    s2 = _state(folder)
    assert "fig9" not in calls and "contour_pair" in calls and "predicted_vs_simulated" in calls
    assert s2["fig9_torques.png"] == s1["fig9_torques.png"] and s2["fig9_torques.svg"] == s1["fig9_torques.svg"]
    assert s2["predicted_vs_simulated.png"][1] != s1["predicted_vs_simulated.png"][1]

    # an edited figure file is never embedded: it is drawn again
    calls.clear()
    (folder / "figures" / "fig9_torques.png").write_bytes(b"not a png")
    build_report(folder, svg=True)
    assert calls.count("fig9") == 1
    assert (folder / "figures" / "fig9_torques.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _recorded(folder) -> set[str]:
    return set(json.loads((folder / "manifest.json").read_text())["files"])


def _svg_folder(tmp_path, name):
    folder = make_ccd_folder(tmp_path / name)
    fit_surrogate(folder)
    return folder


@pytest.fixture(scope="module")
def _reported_once(tmp_path_factory):
    """A fitted CCD folder reported once without SVGs, for the module's tests to copy."""
    folder = _svg_folder(tmp_path_factory.mktemp("reported"), "f")
    build_report(folder)
    return folder


@pytest.fixture
def reported(_reported_once, tmp_path):
    """A copy of that folder: what ``build_report(folder)`` left (the manifest keys files by content)."""
    folder = tmp_path / "f"
    shutil.copytree(_reported_once, folder, symlinks=True)
    return folder


@pytest.fixture(scope="module")
def _svgs_added(_reported_once, tmp_path_factory):
    """A copy of the reported folder reported again with ``svg=True``; and the state it had before."""
    folder = tmp_path_factory.mktemp("svgs_added") / "f"
    shutil.copytree(_reported_once, folder, symlinks=True)  # file times too: the state is the original's
    before = _state(folder)
    build_report(folder, svg=True)
    return folder, before


def test_svgs_are_written_on_request_only_and_never_left_looking_current(_reported_once, _svgs_added, tmp_path,
                                                                        monkeypatch):
    from doe.report import fig_diagnostics

    figures0 = _reported_once / "figures"
    pngs = sorted(p.stem for p in figures0.glob("*.png"))
    assert pngs and not list(figures0.glob("*.svg"))
    assert not any(n.endswith(".svg") for n in _recorded(_reported_once))
    assert ", .svg)" not in (_reported_once / "report.html").read_text()  # the captions name the PNG only

    # asked for on the finished folder: an SVG beside every PNG; each PNG keeps its bytes and time stamp
    folder = tmp_path / "f"
    shutil.copytree(_svgs_added[0], folder, symlinks=True)
    s0 = _svgs_added[1]
    figures = folder / "figures"
    s1 = _state(folder)
    assert sorted(p.stem for p in figures.glob("*.svg")) == pngs
    assert {n: s1[n] for n in s0} == s0
    assert {f"figures/{n}.svg" for n in pngs} <= _recorded(folder)
    assert "(figures/predicted_vs_simulated.png, .svg)" in (folder / "report.html").read_text()

    # a file of the user's with an SVG's name is not the report's: it stays
    (figures / "mine.svg").write_text("<svg/>")
    # built again without the request: every SVG the report wrote goes, from disk and manifest,
    # and nothing is drawn again (the PNGs are current)
    calls = []
    _count(monkeypatch, fig_diagnostics, "predicted_vs_simulated", calls)
    build_report(folder)
    assert calls == []
    assert [p.name for p in figures.glob("*.svg")] == ["mine.svg"]
    assert not any(n.endswith(".svg") for n in _recorded(folder))
    assert {n: _state(folder)[n] for n in s0} == s0


def test_an_svg_added_later_is_the_svg_drawn_with_its_png(_svgs_added, ccd_report):
    # the SVG keeps the layout its PNG's draw solves: asked for later, it is the same file as the
    # SVG of the same folder reported with SVGs at once (ccd_report: the same folder, svg=True)
    (later, _), (at_once, _) = _svgs_added, ccd_report
    names = sorted(p.name for p in (at_once / "figures").iterdir())
    assert names == sorted(p.name for p in (later / "figures").iterdir())
    assert any(n.endswith(".svg") for n in names)
    for n in names:
        assert (later / "figures" / n).read_bytes() == (at_once / "figures" / n).read_bytes(), n


def test_the_studys_report_table_asks_for_svgs(tmp_path):
    folder = _svg_folder(tmp_path, "f")
    info = json.loads((folder / "study.json").read_text())
    info["study"]["report"] = {"svg": True}
    (folder / "study.json").write_text(json.dumps(info))
    build_report(folder)
    figures = folder / "figures"
    assert sorted(p.stem for p in figures.glob("*.svg")) == sorted(p.stem for p in figures.glob("*.png"))
    build_report(folder, svg=False)  # the call's answer wins over the study's
    assert not list(figures.glob("*.svg"))
