"""The phases that simulate nothing (the workspace analysis and its maps, the report) tell the
progress callback as the simulations do: a fixed total, a count that only grows to it, and
``doe run``'s bar shows them with an ETA on a terminal and one closing line in a log."""

from __future__ import annotations

import io
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

REPO = Path(__file__).resolve().parents[2]


def _check(events, phase: str) -> None:
    assert events and {e.phase for e in events} == {phase}
    total = events[0].total
    assert total > 1 and all(e.total == total for e in events)
    done = [e.done for e in events]
    assert done[0] == 0 and done[-1] == total and done == sorted(done)
    assert len(set(done)) == total + 1  # every step told once
    elapsed = [e.elapsed for e in events]
    assert elapsed == sorted(elapsed) and elapsed[0] >= 0.0


def test_the_report_tells_each_part_drawn(tmp_path):
    sys.path.insert(0, str(REPO / "tests" / "report"))
    from shipped_folders import shipped_like_folder

    from doe.report import build_report

    folder = shipped_like_folder("cable_lift_ccd", tmp_path / "ccd")
    events = []
    build_report(folder, progress=events.append)
    _check(events, "report")
    assert {e.unit for e in events} == {"steps"}
    assert (folder / "report.html").is_file()


def test_the_workspace_step_tells_the_analysis_and_the_maps(tmp_path, monkeypatch):
    from doe.campaign.study_steps import CampaignContext, _run_workspace
    from doe.commands.workspace import task_of
    from doe.folder.manifest import Manifest
    from doe.study import load_study
    from doe.summary import Timings

    # a cache of this test's own: the first run computes the analysis, the second reads it back,
    # whatever other tests of the session put in theirs
    monkeypatch.setenv("HOBM_DOE_CACHE_DIR", str(tmp_path / "cache"))
    study = load_study(REPO / "studies" / "cable_lift_ccd.toml")
    plan = SimpleNamespace(task=task_of(study), margins=None, study=study)
    totals = []
    for run in ("computed", "cached"):
        out = tmp_path / run
        out.mkdir()
        events, drawn = [], []
        ctx = CampaignContext(out, Manifest(out), Timings(0.0), "h", plan=plan,
                              sim=SimpleNamespace(progress=events.append),
                              draw_maps=lambda analysis, folder: drawn.append(folder) or [])
        files = _run_workspace(ctx, None)
        _check(events, "workspace")
        assert drawn == [out / "workspace"]
        assert [Path(f).name for f in files] == ["workspace.json"]
        assert ("read from the cache" in " ".join(ctx.clock.notes)) == (run == "cached")
        totals.append(events[0].total)
    # computed: the margins, the maps, the placement, then the maps drawn; cached: the read, the maps drawn
    assert totals == [4, 2]


@pytest.mark.parametrize("tty", [True, False])
def test_the_bar_shows_a_phase_of_steps_with_an_eta(tty):
    from doe.commands.run import ProgressBar
    from doe.summary import ProgressEvent

    class Stream(io.StringIO):
        def isatty(self):
            return tty

    out = Stream()
    bar = ProgressBar(out, min_interval=0.0)
    for done in range(5):
        bar(ProgressEvent("report", done, 4, 0.5 * done, unit="steps"))
    lines = [ln for ln in out.getvalue().replace("\r", "\n").splitlines() if ln.strip()]
    assert lines[-1].split()[:3] == ["report", "[########################]", "4/4"]
    assert "steps/s" in lines[-1] and "done in 2.0 s" in lines[-1]
    if tty:
        assert any("ETA 00:01" in ln for ln in lines)  # 2 steps in 1 s, 2 to go
    else:
        assert lines == lines[-1:]  # a log gets the closing line only


def test_a_closing_line_is_not_padded_to_the_phase_before():
    from doe.commands.run import ProgressBar
    from doe.summary import ProgressEvent

    out = io.StringIO()
    bar = ProgressBar(out)
    bar(ProgressEvent("refine", 8, 8, 0.1, label="refine round 4 (uncertainty 2.9 %)"))
    bar(ProgressEvent("workspace", 3, 3, 4.2, unit="steps"))
    lines = out.getvalue().replace("\r", "").splitlines()
    assert len(lines) == 2 and lines[1].startswith(" workspace") and lines[1] == lines[1].rstrip()
