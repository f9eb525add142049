"""Report of the cable-lift CCD: figures, tables equal to surrogate.json and results.csv, summary."""

from __future__ import annotations

import json
import re

import numpy as np
import pandas as pd
import pytest

from report_folders import BETA, FACTORS, LIMIT_CHECKS, true_limit
from doe.report import ReportError, build_report
from figchecks import check_figure
from htmltables import frame, number, parse

#: each figure and labels its SVG must show (axis labels with units, the target line's label)
FIGURES = {
    "contour_friction_mass": ("friction [N·m]", "mass [kg]", "predicted peak effort [N]", "120 N"),
    "contour_friction_acceleration": ("friction [N·m]", "acceleration [m/s²]", "120 N"),
    "contour_mass_acceleration": ("mass [kg]", "acceleration [m/s²]", "120 N"),
    "limit_vs_friction": ("friction [N·m]", "acceleration limit [m/s²]", "mass = 10 kg", "mass = 30 kg"),
    "limit_map": ("friction [N·m]", "mass [kg]", "acceleration limit [m/s²]"),
    "window_friction": ("friction [N·m]", "predicted peak effort [N]", "optimum friction"),
    "predicted_vs_simulated": ("simulated peak effort [N]", "predicted peak effort [N]", "design runs (n = 17)", "(n = 8)"),
    "residuals_vs_fitted": ("fitted peak effort [N]", "residual"),
    "normal_probability": ("studentized residual", "normal quantile"),
    "pareto_effects": ("standardised effect", "friction^2", "mass*acceleration"),
}


@pytest.fixture
def report(ccd_report):
    folder, html = ccd_report
    return folder, html.read_text()


def _split(d: dict) -> pd.DataFrame:
    return pd.DataFrame(d["data"], index=d["index"], columns=d["columns"])


def test_every_figure_as_png_svg_and_embedded(report):
    folder, html = report
    ids = set(re.findall(r'<figure id="fig-([^"]+)"', html))
    assert len(parse(html).images) == len(list((folder / "figures").glob("*.png")))
    embedded = dict(re.findall(r'<figure id="fig-([^"]+)"><img alt="[^"]*" src="([^"]+)"', html))
    for name, labels in FIGURES.items():
        assert name in ids
        check_figure(folder, name, labels, embedded=embedded)


@pytest.mark.parametrize("key, table_id", [("coefficients", "coefficients"),
                                           ("natural_coefficients", "natural-coefficients"),
                                           ("anova", "anova")])
def test_model_tables_equal_surrogate_json(report, key, table_id):
    folder, html = report
    ref = _split(json.loads((folder / "surrogate.json").read_text())[key])
    shown = frame(html, table_id)
    assert list(shown.iloc[:, 0]) == [str(i) for i in ref.index]
    for col in ref.columns:
        got = shown[col].map(number).to_numpy(float)
        want = ref[col].to_numpy(float)
        # round-off of the solver (below 1e-9 of the column's largest magnitude) is shown as 0
        atol = 1e-9 * np.nanmax(np.abs(want)) if col in ("coef", "ci_low", "ci_high", "sum_sq", "mean_sq") else 0
        np.testing.assert_allclose(got, want, rtol=1e-5, atol=atol, equal_nan=True)


def test_statistics_and_validation_equal_surrogate_json(report):
    folder, html = report
    doc = json.loads((folder / "surrogate.json").read_text())
    for table_id, ref in (("fit-stats", doc["statistics"]), ("validation", doc["validation"])):
        shown = frame(html, table_id).set_index("key")["value"]
        numeric = {k: v for k, v in ref.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
        assert numeric
        for k, v in numeric.items():
            assert number(shown[k]) == pytest.approx(v, rel=1e-5), k


def test_limit_check_table_equals_csv(report):
    folder, html = report
    ref = pd.read_csv(folder / "limit_check.csv")
    shown = frame(html, "limit-check")
    assert len(shown) == len(LIMIT_CHECKS)
    # headers in words with units: the factor's, and the solve factor's for limits and their error
    for col, head in (("friction", "friction [N·m]"), ("mass", "mass [kg]"),
                      ("true_limit", "true limit [m/s²]"), ("surrogate_limit", "surrogate limit [m/s²]"),
                      ("error", "error [m/s²]")):
        np.testing.assert_allclose(shown[head].map(number), ref[col], rtol=1e-5)


def test_campaign_table_equals_results_csv(report):
    folder, html = report
    res = pd.read_csv(folder / "results.csv")
    shown = frame(html, "design-results")
    assert list(shown["run_id"].astype(int)) == list(res["run_id"])
    assert list(shown["status"]) == list(res["status"])
    np.testing.assert_allclose(shown["peak_effort [N]"].map(number), res["peak_effort"], rtol=1e-5, equal_nan=True)
    fails = frame(html, "failures")
    assert list(fails["reason"]) == list(res.loc[res.status != "done", "reason"])
    timings = json.loads((folder / "timings.json").read_text())
    shown_t = frame(html, "timings").set_index("phase")["seconds"]
    for k, v in timings["phases"].items():
        assert number(shown_t[k]) == pytest.approx(v, rel=1e-5)


def test_summary_against_the_known_quadratic(report):
    """The summary's limit and best friction are the true function's, within the fit's noise."""
    folder, html = report
    (_, _, flo, fhi), (_, _, mlo, mhi), _ = FACTORS
    fc, mc = 0.5 * (flo + fhi), 0.5 * (mlo + mhi)
    limit = float(re.search(r'id="summary-limit">([^<]+)<', html).group(1))
    assert limit == pytest.approx(true_limit(fc, mc), abs=0.02)
    # dE/df = 0 at the centre of mass and acceleration: coded f* = -b_f / (2 b_ff)
    best = fc + (-BETA["f"] / (2 * BETA["ff"])) * 0.5 * (fhi - flo)
    assert float(re.search(r'id="summary-best">([^<]+)<', html).group(1)) == pytest.approx(best, abs=0.1)
    assert "held-out validation runs" in html


def test_surrogate_without_results_is_named(tmp_path, ccd_report):
    import shutil

    folder = tmp_path / "copy"
    shutil.copytree(ccd_report[0], folder)
    (folder / "results.csv").unlink()
    with pytest.raises(ReportError, match="results.csv not found"):
        build_report(folder)


def test_workspace_margins_table_equals_workspace_json(tmp_path):
    """doe run writes workspace/workspace.json; the report's margins table shows its numbers."""
    import json

    from doe.report import build_report
    from report_folders import make_ccd_folder
    from sim_backend.cable_lift import CableLiftBackend
    from doe.report.fig_workspace import write_workspace_maps
    from doe.campaign.workspace import write_workspace_json
    from sim_backend.workspace import analyse_workspace

    folder = make_ccd_folder(tmp_path / "ccd")
    backend = CableLiftBackend()
    analysis = analyse_workspace(backend.task(backend.prepare({})))
    write_workspace_maps(analysis, folder / "workspace")
    write_workspace_json(analysis, folder / "workspace")
    page = build_report(folder).read_text()
    w = json.loads((folder / "workspace" / "workspace.json").read_text())
    assert 'id="workspace-margins"' in page
    assert f"{w['hobm_min_margin']:.6g}" in page and f"{w['lwr_min_margin']:.6g}" in page
    assert page.count('src="data:image/png;base64,') >= 2


def test_conditions_block_states_what_was_simulated(report):
    folder, html = report
    study = json.loads((folder / "study.json").read_text())
    block = html[html.index('id="conditions"'):html.index('id="summary"')]
    assert study["study_hash"] in block
    for f in study["study"]["factors"]:
        assert f["name"] in block
    # HOBM and LWR spelled out once, every status word of the page explained
    assert "hand-operated balanced manipulator" in html and "lightweight robot" in html
    gloss = html[html.index('id="glossary"'):]
    for word in ("inside", "all_feasible", "none_feasible", "extrapolation"):
        assert f"<code>{word}</code>" in gloss


def test_eigenvectors_are_a_matrix_of_the_factors(report):
    folder, html = report
    can = json.loads((folder / "surrogate.json").read_text())["canonical"]
    shown = frame(html, "eigenvectors")
    vec = np.asarray(can["eigenvectors"], float)
    assert shown.shape == (vec.shape[0], vec.shape[1] + 1)
    np.testing.assert_allclose(shown.iloc[:, 1:].map(number).to_numpy(float), vec, rtol=1e-5, atol=1e-9)


def test_every_id_on_the_page_is_unique(report):
    """An anchor, a script's getElementById and a reader's link each find one element."""
    import collections

    _, html = report
    ids = collections.Counter(re.findall(r'\sid="([^"]+)"', html))
    assert ids and not [i for i, n in ids.items() if n > 1]


def test_a_model_readme_is_rendered_markdown_with_its_html_escaped(report):
    """Tables and code of the README become HTML; a tag or a javascript: link in it stays text."""
    from doe.report.conditions import render_markdown

    out = render_markdown("| a | b |\n|---|---|\n| 1 | 2 |\n\n`x = 1`\n\n<script>alert(1)</script>\n\n"
                          "[click](javascript:alert(1))\n")
    assert "<table>" in out and "<td>1</td>" in out and "<code>x = 1</code>" in out
    assert "<script>" not in out and "&lt;script&gt;" in out and 'href="javascript' not in out
    _, html = report
    appendix = html[html.index('id="model-readmes"'):]
    assert "<pre class=\"readme\">" not in appendix and "<table>" in appendix  # the model's parameter table
