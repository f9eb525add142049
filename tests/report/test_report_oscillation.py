"""Report of a study with traces (oscillation_vs_friction): Fig. 10, efforts, campaign, errors."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest

from report_folders import DT, make_oscillation_folder
from doe.cli import main
from doe.report import ReportError, build_report, load_folder
from doe.report.sections_oscillation import run_stop_time
from doe.report.inputs import stop_time
from figchecks import check_figure
from htmltables import frame, number, parse


def test_figures_written_and_embedded(osc_folder):
    folder, _ = osc_folder
    out = build_report(folder, svg=True)  # the labels are read from the SVGs
    assert out == folder / "report.html"
    text = out.read_text()
    embedded = dict(re.findall(r'<figure id="fig-([^"]+)"><img alt="[^"]*" src="([^"]+)"', text))
    check_figure(folder, "fig10_oscillation", ("angle", "[rad]", "time after the stop [s]"), embedded)
    check_figure(folder, "effort_vs_friction", ("friction [N·m]", "peak robot effort [N]"), embedded)
    page = parse(text)
    assert len(page.images) == 2
    assert all(img["src"].startswith("data:image/png;base64,") for img in page.images)
    # self-contained: nothing on the page points outside it
    assert all(link.startswith(("#", "data:")) for link in page.links)
    assert "http://" not in out.read_text() and "https://" not in out.read_text()


def test_effort_table_equals_results_csv(osc_folder):
    folder, _ = osc_folder
    html = build_report(folder).read_text()
    res = pd.read_csv(folder / "results.csv")
    shown = frame(html, "oscillation-results")
    assert len(shown) == len(res)
    for _, row in shown.iterrows():
        ref = res[res.run_id == int(row["run_id"])].iloc[0]
        for col, head in (("friction", "friction [N·m]"), ("peak_effort", "peak_effort [N]"),
                          ("peak_effort_motion", "peak_effort_motion [N]"),
                          ("peak_effort_after_stop", "peak_effort_after_stop [N]")):
            assert number(row[head]) == pytest.approx(ref[col], rel=1e-5)
    camp = frame(html, "design-results")
    assert list(camp["status"]) == list(res["status"])


def test_stop_time_from_the_model_events_and_from_the_trace(tmp_path):
    folder, t_stop = make_oscillation_folder(tmp_path / "a")
    sf = load_folder(folder)
    row = sf.results.iloc[0]
    ts, how = run_stop_time(sf, row, sf.traces[row.run_id])
    assert ts == pytest.approx(t_stop, abs=1e-12) and "events.csv" in how
    # without traces/events.csv, the trace alone gives it within one sample
    folder2, _ = make_oscillation_folder(tmp_path / "b", with_trajectory=False)
    sf2 = load_folder(folder2)
    ts2, how2 = run_stop_time(sf2, sf2.results.iloc[0], sf2.traces["1"])
    assert 0.0 <= ts2 - t_stop <= DT and "trace" in how2
    assert stop_time(sf2.traces["1"]) == ts2


def test_failed_runs_listed_with_reasons(osc_folder):
    folder, _ = osc_folder
    res = pd.read_csv(folder / "results.csv", dtype={"reason": object})
    res.loc[2, ["peak_effort", "peak_effort_motion", "peak_effort_after_stop"]] = np.nan
    res.loc[2, "status"] = "failed"
    res.loc[2, "reason"] = "simulation diverged: non-finite state or force"
    res.to_csv(folder / "results.csv", index=False)
    html = build_report(folder).read_text()
    fails = frame(html, "failures")
    assert list(fails["run_id"]) == [str(res.loc[2, "run_id"])]
    assert fails["reason"].iloc[0] == "simulation diverged: non-finite state or force"
    # the failed run has no curve in Fig. 10 and no row in the effort table
    assert str(res.loc[2, "run_id"]) not in list(frame(html, "oscillation-results")["run_id"])


@pytest.mark.parametrize("remove, named", [
    ("design.csv", "design.csv"),
    ("results.csv", "results.csv"),
])
def test_missing_file_is_named(osc_folder, remove, named, capsys):
    folder, _ = osc_folder
    (folder / remove).unlink()
    with pytest.raises(ReportError, match=named):
        build_report(folder)
    assert main(["report", str(folder)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and named in err and err.startswith("doe report: error:")


def test_empty_or_absent_folder(tmp_path, capsys):
    with pytest.raises(ReportError, match="results.csv not found"):
        build_report(tmp_path)
    with pytest.raises(ReportError, match="not found"):
        build_report(tmp_path / "nope")


def test_unreadable_csv_is_named(osc_folder):
    folder, _ = osc_folder
    (folder / "results.csv").write_text("status\n")
    with pytest.raises(ReportError, match=r"results.csv: missing column\(s\) run_id"):
        build_report(folder)


def test_cli_prints_the_report_path(osc_folder, capsys):
    folder, _ = osc_folder
    assert main(["report", str(folder)]) == 0
    assert capsys.readouterr().out.strip() == str(folder / "report.html")


def test_summary_names_the_best_simulated_friction(osc_folder):
    """The summary's best friction is the level with the lowest peak effort in results.csv."""
    import re

    folder, _ = osc_folder
    html = build_report(folder).read_text()
    res = pd.read_csv(folder / "results.csv")
    best = res.loc[res.peak_effort.idxmin()]
    summary = re.sub(r"<[^>]+>", "", html[html.find('id="summary"'):html.find("</div>", html.find('id="summary"'))])
    m = re.search(r"Best friction of those simulated: friction = ([0-9.eE+-]+)", summary)
    assert m and float(m.group(1)) == pytest.approx(best.friction, rel=1e-3)


def test_the_best_level_states_its_resolution_and_the_interpolated_minimum():
    """Levels 10, 20, 30, 40 of y = (x - 23)^2 + 90: best simulated 20 (+-5); the parabola through
    20, 30 and its left neighbour is y itself, so its vertex is exactly 23."""
    import pandas as pd

    from doe.report.summary import _best_resolution

    d = pd.DataFrame({"friction": [10.0, 20.0, 30.0, 40.0]})
    d["peak_effort"] = (d.friction - 23.0) ** 2 + 90.0
    text = _best_resolution(d, "friction", "peak_effort", {"friction": "N*m"})
    assert "±5" in text and "friction = 23" in text and "interpolated" in text
    # at the end of the levels: no vertex, and it says the best may lie beyond
    edge = _best_resolution(d.assign(peak_effort=d.friction), "friction", "peak_effort", {})
    assert "beyond" in edge and "parabola" not in edge
