"""SVG copies of the figures and maps: written only when asked (``--svg``, ``[report] svg``), never left stale.

A small study of the real cable-lift model (it has a cooperative task, so the
run draws workspace maps too) is run three times into one folder: without the
request, with ``svg=True`` (what ``doe run --svg`` passes), and without it
again. Every PNG keeps its bytes throughout, and the SVGs exist exactly while
they are asked for, on disk and in the manifest. The first run is the module's,
copied for each test (a finished folder is its files).
"""

from __future__ import annotations

import json
import shutil

import pytest

from doe.cli import main
from doe.folder.manifest import MANIFEST_NAME
from doe.pipeline import run_study
from real_study import CRASH_STUDY

SVG_TABLE = "\n[report]\nsvg = true\n"


def _study(tmp_path, extra: str = "", name: str = "study.toml"):
    path = tmp_path / name
    # a three-level design fits the first-order model: the report has its fit's figures
    path.write_text(CRASH_STUDY.format(levels=3).replace("fit = false", 'fit = true\nmodel = "interaction"')
                    + extra)
    return path


def _files(out, suffix):
    return {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob(f"*{suffix}"))}


def _recorded_svgs(out):
    return sorted(n for n in json.loads((out / MANIFEST_NAME).read_text())["files"] if n.endswith(".svg"))


def _pairs(out):
    """The PNG figures and maps of ``out``, and those that have an SVG beside them (folder-relative stems)."""
    pngs = {n[:-4] for n in _files(out, ".png")}
    svgs = {n[:-4] for n in _files(out, ".svg")}
    return pngs, svgs


@pytest.fixture(scope="module")
def _run_once(tmp_path_factory):
    """The study run whole once without the request: ``(study file, folder)``."""
    root = tmp_path_factory.mktemp("plain")
    path = _study(root)
    run_study(path, out=root / "out")
    return path, root / "out"


@pytest.fixture
def plain(_run_once, tmp_path):
    """A copy of that folder, and the study file that made it."""
    path, built = _run_once
    out = tmp_path / "out"
    shutil.copytree(built, out, symlinks=True)
    return path, out


def test_svgs_exist_exactly_while_asked_for_and_the_pngs_never_change(plain):
    path, out = plain
    pngs0 = _files(out, ".png")
    assert "workspace/workspace_top.png" in pngs0 and any(n.startswith("figures/") for n in pngs0)
    assert _files(out, ".svg") == {} and _recorded_svgs(out) == []

    s = run_study(path, out=out, svg=True)
    pngs, svgs = _pairs(out)
    assert svgs == pngs  # an SVG beside every figure and map
    assert _recorded_svgs(out) == sorted(f"{n}.svg" for n in pngs)
    assert _files(out, ".png") == pngs0
    assert s.runs_simulated == 0

    run_study(path, out=out)  # the request not repeated: the SVGs go, none is claimed as current
    assert _files(out, ".svg") == {} and _recorded_svgs(out) == []
    assert _files(out, ".png") == pngs0


def test_the_study_key_asks_for_svgs_as_the_option_does(plain, tmp_path):
    """One run by the key: an SVG beside every picture; the key enters no result (the study hash)."""
    from doe.study import load_study

    path, by_key = plain
    keyed = _study(tmp_path, SVG_TABLE, name="keyed.toml")
    assert load_study(keyed).hash() == load_study(path).hash()
    # the folder of the study without the key: the keyed study is the same study, asking for SVGs
    assert run_study(keyed, out=by_key).runs_simulated == 0
    pngs, svgs = _pairs(by_key)
    assert pngs and svgs == pngs
    b = json.loads((by_key / "study.json").read_text())
    assert b["study"]["report"] == {"svg": True}


@pytest.mark.parametrize("table, key, allowed", [
    ('\n[report]\nsvg = "yes"\n', "[report.svg]", "expected true or false"),
    ("\n[report]\nformat = \"svg\"\n", "[report.format]", "allowed: 'svg'"),
])
def test_a_bad_report_table_is_one_line_naming_file_and_key(tmp_path, capsys, table, key, allowed):
    path = _study(tmp_path, table)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and key in err[0] and allowed in err[0]
    assert not (tmp_path / "out").exists()  # refused before any folder is made
