"""``doe report`` on a results folder whose files were edited by hand: one line, exit 2, nothing written.

A finished folder is the tool's output, but an engineer may trim a table, rename
a column or copy files between folders. Each edit below is one a random mutation
of the folder's tables makes (one cell, a column dropped or renamed, the rows
removed), and a report that trusted the files would end in a traceback
(IndexError, KeyError, TypeError, ValueError) on it. The report must either
render or name the file and what is wrong with it in one line, and write nothing.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

REPORT_TESTS = Path(__file__).resolve().parents[1] / "report"
if str(REPORT_TESTS) not in sys.path:
    sys.path.insert(0, str(REPORT_TESTS))

import report_folders as rf  # noqa: E402


@pytest.fixture(scope="module")
def workspace_analysis():
    from sim_backend.cable_lift import CableLiftBackend
    from sim_backend.workspace import analyse_workspace

    backend = CableLiftBackend()
    return analyse_workspace(backend.task(backend.prepare({})))


@pytest.fixture(scope="module")
def refined_template(tmp_path_factory, workspace_analysis):
    """A CCD folder laid out as a refined ``doe run`` writes it: the paper's quadratic in
    surrogate_quadratic.json, the headline surrogate in surrogate.json, refine.csv, limits.csv,
    limit_check.csv and workspace/workspace.json."""
    from doe.report.fig_workspace import write_workspace_maps
    from doe.campaign.workspace import write_workspace_json

    folder = rf.make_ccd_folder(tmp_path_factory.mktemp("tpl") / "ccd")
    rs = rf.fit_surrogate(folder)
    shutil.copy(folder / "surrogate.json", folder / "surrogate_quadratic.json")
    rows = []
    for f in (1.0, 2.75, 4.5):
        for m in (15.0, 28.0):
            lim = float(rs.limit("acceleration", target=rf.TARGET, friction=f, mass=m).value)
            truth = rf.true_limit(f, m)
            rows.append({"friction": f, "mass": m, "nominal_limit": lim, "conservative_limit": lim - 0.01,
                         "status": "inside", "conservative_status": "inside", "simulator_limit": truth,
                         "simulator_status": "inside", "rel_error": abs(lim - truth) / truth, "confirmed": True})
    pd.DataFrame(rows).to_csv(folder / "limits.csv", index=False)
    jumps = [{**{k: r[k] for k in ("friction", "mass")}, "jump": 0, "side": side,
              **{k: r[k] for k in ("nominal_limit", "status", "simulator_limit", "simulator_status", "rel_error")}}
             for r, side in zip(rows[:2], (-1, 1))]
    pd.DataFrame(jumps).to_csv(folder / "verify_jumps.csv", index=False)
    pd.DataFrame([{"round": 0, "runs": 0, "check_runs": 6, "simulations": 20, "refine_runs": 0,
                   "training_runs": 14, "max_rel_error": 0.004, "stop": "tolerance"}]).to_csv(
        folder / "refine.csv", index=False)
    write_workspace_maps(workspace_analysis, folder / "workspace")
    write_workspace_json(workspace_analysis, folder / "workspace")
    return folder


@pytest.fixture
def folder(tmp_path, refined_template):
    out = tmp_path / "ccd"
    shutil.copytree(refined_template, out)
    return out


def test_the_unedited_folder_renders(folder):
    from doe.report import build_report

    page = build_report(folder).read_text()
    assert 'id="refined"' in page and 'table id="limits"' in page and 'id="workspace-margins"' in page


def _csv(folder: Path, name: str, edit) -> None:
    df = pd.read_csv(folder / name)
    df = edit(df)
    df.to_csv(folder / name, index=False)


def _json(folder: Path, name: str, edit) -> None:
    doc = json.loads((folder / name).read_text())
    edit(doc)
    (folder / name).write_text(json.dumps(doc))


def _set(df: pd.DataFrame, col: str, value) -> pd.DataFrame:
    df[col] = df[col].astype(object)
    df.loc[2, col] = value
    return df


def _pop(key, *path):
    def edit(doc):
        node = doc
        for k in path:
            node = node[k]
        del node[key]
    return edit


def _put(value, *path):
    def edit(doc):
        node = doc
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = value
    return edit


CSV_EDITS = [
    ("results.csv", lambda d: d.iloc[:0], "no rows"),
    ("design.csv", lambda d: d.iloc[:0], "no rows"),
    ("refine.csv", lambda d: d.iloc[:0], "no rows"),
    ("refine.csv", lambda d: d.assign(simulations="many"), "column 'simulations' must hold numbers"),
    ("refine.csv", lambda d: d.assign(simulations=np.nan), "'simulations' must hold a finite number in every row"),
    ("limits.csv", lambda d: d.drop(columns="conservative_limit"), "missing column(s) conservative_limit"),
    ("limits.csv", lambda d: d.rename(columns={"friction": "mu"}), "missing column(s) friction"),
    ("limits.csv", lambda d: _set(d, "rel_error", "small"), "column 'rel_error' must hold numbers"),
    ("verify_jumps.csv", lambda d: d.drop(columns="side"), "missing column(s) side"),
    ("verify_jumps.csv", lambda d: _set(d, "rel_error", "small"), "column 'rel_error' must hold numbers"),
    ("limit_check.csv", lambda d: d.drop(columns="true_limit"), "missing column(s) true_limit"),
    ("validation.csv", lambda d: d.drop(columns="friction"), "missing column(s) friction"),
    ("results.csv", lambda d: _set(d, "peak_effort", "x"), "response column 'peak_effort' must hold numbers"),
    ("results.csv", lambda d: _set(d, "acceleration", np.nan), "'acceleration' must hold a finite number in every row"),
    ("design.csv", lambda d: _set(d, "mass", np.inf), "'mass' must hold a finite number in every row"),
    ("design.csv", lambda d: _set(d, "mass", -1e308), "far outside the study's range"),
    ("design.csv", lambda d: _set(d, "mass_coded", "x"), "coded column 'mass_coded' must hold numbers"),
]


@pytest.mark.parametrize("name, edit, needle", CSV_EDITS, ids=[f"{c[0]}: {c[2][:30]}" for c in CSV_EDITS])
def test_an_edited_table_is_one_line(folder, refused, name, edit, needle):
    _csv(folder, name, edit)
    refused(["report", folder], name, needle)
    assert not (folder / "report.html").exists()


JSON_EDITS = [
    ("study.json", _put(1, "versions"), "versions must be an object or null"),
    ("study.json", _put({"mujoco": ["x"]}, "versions"), "versions.mujoco must be a string or null"),
    ("workspace/workspace.json", _put("x", "placement"), "placement must be an object"),
    ("workspace/workspace.json", _pop("segments"), "segments is missing"),
    ("workspace/workspace.json", _put([], "hobm_min_time"), "hobm_min_time must be a number or null"),
    ("workspace/workspace.json", _put("x", "lwr_min_xyz"), "lwr_min_xyz must be an array"),
    ("workspace/workspace.json", _put([1.0], "lwr_min_xyz"), "lwr_min_xyz must list 3 numbers"),
    ("workspace/workspace.json", _pop("best_base", "placement"), "placement.best_base is missing"),
]


@pytest.mark.parametrize("name, edit, needle", JSON_EDITS, ids=[c[2][:40] for c in JSON_EDITS])
def test_an_edited_json_file_is_one_line(folder, refused, name, edit, needle):
    _json(folder, name, edit)
    refused(["report", folder], name, needle)
    assert not (folder / "report.html").exists()


def test_a_refined_folder_never_borrows_the_quadratics_limit_check_as_its_accuracy(folder):
    """limits.csv without grid points: the headline states no accuracy, and the methods table
    gives the paper's quadratic its own error (limit_check.csv), not the refined surrogate."""
    import re

    from doe.report import build_report

    _csv(folder, "limits.csv", lambda d: d.iloc[:0])
    page = build_report(folder).read_text()
    assert 'id="summary-accuracy"' not in page
    methods = page[page.index('<table id="methods"'):]
    methods = methods[:methods.index("</table>")]
    rows = re.findall(r"<tr>(.*?)</tr>", methods)
    paper, refined = rows[1], rows[2]  # after the header
    assert "%" in paper and "–" in refined and "%" not in refined.split("</td>")[2]


def test_tables_without_rows_and_the_writers_nulls_still_render(folder):
    """What the writers may write renders: a limit check or a grid of no points, a placement
    whose gain was not computed (null), an LWR that never came near a singularity (null)."""
    from doe.report import build_report

    for name in ("limit_check.csv", "limits.csv", "validation.csv"):
        _csv(folder, name, lambda d: d.iloc[:0])
    _json(folder, "workspace/workspace.json", _put(None, "placement", "gain"))
    _json(folder, "workspace/workspace.json", _put(None, "lwr_min_time"))
    _json(folder, "workspace/workspace.json", _put(None, "lwr_min_xyz"))
    page = build_report(folder).read_text()
    assert "gain – over" in page
    assert "Largest error there: – (limits.csv holds no grid points)" in page
