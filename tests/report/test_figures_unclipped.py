"""Every figure of the three shipped studies' reports, checked for text cut off at the canvas edge.

The figures are caught as they are saved (``doe.report._style.SAVE_HOOKS``) while
the report of a prepared folder shaped like each shipped study is built, and the
workspace maps are drawn from each shipped study's own task; each is measured with
matplotlib's tight bounding boxes against the canvas
(:func:`doe.report.figcheck.clipped_texts`). The page is then opened in headless
Chromium: every image decodes and fits the column it sits in.
"""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from chromium import check_page, executable
from doe.report import _style, build_report
from doe.report.fig_workspace import write_workspace_maps
from doe.report.figcheck import clipped_texts
from report_folders import make_oscillation_folder
from shipped_folders import shipped_like_folder, workspace_analysis

SHIPPED = ("cable_lift_ccd", "oscillation_vs_friction", "coupled_torques")

#: figures every report of that shape must draw (a figure silently dropped would pass the check)
EXPECTED = {
    "cable_lift_ccd": {"contour_friction_mass", "contour_friction_acceleration", "contour_mass_acceleration",
                       "limit_vs_friction", "limit_map", "window_friction", "window_range_friction",
                       "predicted_vs_simulated", "residuals_vs_fitted", "pareto_effects",
                       "workspace_top", "workspace_side"},
    "oscillation_vs_friction": {"fig10_oscillation", "effort_vs_friction", "workspace_top", "workspace_side"},
    "coupled_torques": {"contour_mass_motion_time", "limit_vs_base_offset", "limit_map", "window_base_offset",
                        "window_range_base_offset", "fig9_torques", "workspace_top", "workspace_side"},
}


@pytest.fixture(scope="module")
def checked(tmp_path_factory):
    """study -> (report.html, {figure name: clipped texts})."""
    seen: dict[str, list[str]] = {}

    def hook(fig: Figure, name: str) -> None:
        seen[name] = clipped_texts(fig)

    out = {}
    _style.SAVE_HOOKS.append(hook)
    try:
        for study in SHIPPED:
            seen = {}
            base = tmp_path_factory.mktemp(study)
            if study == "oscillation_vs_friction":
                folder, _ = make_oscillation_folder(base / study)
            else:
                folder = shipped_like_folder(study, base / study)
            write_workspace_maps(workspace_analysis(study), folder / "workspace")
            html = build_report(folder)
            out[study] = (html, dict(seen))
    finally:
        _style.SAVE_HOOKS.remove(hook)
    return out


@pytest.mark.parametrize("study", SHIPPED)
def test_no_figure_has_clipped_text(checked, study):
    _, seen = checked[study]
    assert EXPECTED[study] <= set(seen), sorted(EXPECTED[study] - set(seen))
    clipped = {name: texts for name, texts in seen.items() if texts}
    assert clipped == {}


def test_the_check_sees_a_clipped_title():
    """The check itself: a title wider than its canvas, and a label pushed off the bottom, are caught."""
    fig = _style.new_figure(width=2.0, height=1.5)
    ax = fig.subplots()
    ax.set_title("a title far too long for a figure two inches wide, it runs off both sides")
    fig.text(0.5, -0.2, "below the canvas")
    found = clipped_texts(fig)
    assert any("far too long" in t and "left" in t and "right" in t for t in found)
    assert any("below the canvas" in t and "bottom" in t for t in found)
    ok = _style.new_figure(width=4.0, height=3.0)
    ok.subplots().set_title("short")
    assert clipped_texts(ok) == []


@pytest.mark.skipif(executable() is None, reason="chromium not installed (tools/test.sh installs it)")
@pytest.mark.parametrize("study", SHIPPED)
def test_images_decode_and_fit_in_chromium(checked, study, tmp_path):
    html, seen = checked[study]
    page = check_page(html, tmp_path / "chromium")
    assert page.broken == []
    assert page.errors == []
    assert page.images >= len(seen)
    assert page.overflow == []


def test_the_warning_of_an_inadequate_surrogate_is_not_clipped(tmp_path):
    """Noisy runs make the quadratic NOT adequate: its limit figures carry the warning, wrapped, inside the canvas."""
    from doe.report.answer import inadequate
    from report_folders import fit_surrogate, make_ccd_folder

    folder = make_ccd_folder(tmp_path / "noisy", noise=40.0)
    rs = fit_surrogate(folder)
    assert inadequate(rs)  # the premise: predicted R² below the threshold
    seen: dict[str, tuple[list[str], str]] = {}

    def hook(fig: Figure, name: str) -> None:
        title = fig._suptitle.get_text() if fig._suptitle is not None else ""
        seen[name] = (clipped_texts(fig), title)

    _style.SAVE_HOOKS.append(hook)
    try:
        build_report(folder)
    finally:
        _style.SAVE_HOOKS.remove(hook)
    warned = {n: v for n, v in seen.items() if "NOT adequate" in v[1]}
    assert {"limit_vs_friction", "limit_map"} <= set(warned)
    for name, (clipped, title) in warned.items():
        assert clipped == [], name
        assert "\n" in title  # a warning longer than the figure is wide is broken into lines


def test_refined_limit_figure_keeps_legend_off_the_warning_and_title():
    """cable_lift_ccd's refined-limit figure had its legend at the right, over the wrapped warning and the title."""
    import itertools

    import pandas as pd

    from doe.report.fig_refine import nominal_vs_conservative

    rows = [{"friction": f, "mass": m, "nominal_limit": 2 - f / 50 - m / 100, "conservative_limit": 1.8 - f / 50 - m / 100,
             "simulator_limit": 2 - f / 50 - m / 100} for f, m in itertools.product((15, 30, 45), (20, 25, 30, 35, 40))]
    warning = ("Warning: the refined surrogate is NOT adequate (leave-one-out predicted R² = 0.773 < 0.80; "
               "validation error 9.1 % of the response range)")
    fig = nominal_vs_conservative(pd.DataFrame(rows), ["friction", "mass"], "acceleration",
                                  {"friction": "N*m", "mass": "kg", "acceleration": "m/s^2"}, 0.95, warning)
    assert clipped_texts(fig) == []
    with _style.style():
        fig.draw_without_rendering()
        r = fig.canvas.get_renderer()
        legend = fig.legends[0].get_window_extent(r)
        for text in (fig._suptitle, fig.axes[0].title):
            assert not legend.overlaps(text.get_window_extent(r)), text.get_text()


def test_effort_vs_friction_legend_lies_outside_the_axes():
    """The target line at 120 N ran through the legend's text when the legend sat inside the axes."""
    import pandas as pd

    from doe.report.fig_oscillation import effort_vs_factor

    f = [0.0, 10.0, 20.0, 30.0, 40.0, 50.0]
    peak = [134.8, 115.0, 96.3, 101.2, 104.5, 106.5]
    df = pd.DataFrame({"status": "done", "friction": f, "peak_effort": peak, "peak_effort_motion": peak,
                       "peak_effort_after_stop": [100.9, 72.5, 57.1, 50.6, 49.5, 44.1]})
    fig = effort_vs_factor(df, "friction", ["peak_effort", "peak_effort_motion", "peak_effort_after_stop"],
                           {"friction": "N*m", "peak_effort": "N"}, 120.0)
    assert clipped_texts(fig) == []
    with _style.style():
        fig.draw_without_rendering()
        r = fig.canvas.get_renderer()
        (legend,) = fig.legends
        assert not legend.get_window_extent(r).overlaps(fig.axes[0].get_window_extent(r))
        labels = [t.get_text() for t in legend.get_texts()]
    assert len(labels) == 3 and "(identical)" in labels[0]  # the hidden duplicate is named, not drawn


def test_the_lwr_reach_is_drawn_over_the_cooperative_outline():
    """cable_lift_ccd: the LWR's reach lies inside the HOBM's, so the cooperative workspace's white
    outline coincides with it; drawn last, the white line hid the reach the legend names."""
    from matplotlib.colors import to_rgba

    from doe.report.fig_workspace import COOP_COLOR, LWR_COLOR, plot_side, plot_top

    a = workspace_analysis("cable_lift_ccd")
    assert a.maps.top_lwr.any() and a.maps.top_coop.any()
    for fig in (plot_top(a.maps, a.margins, a.placement), plot_side(a.maps, a.margins)):
        ax = fig.axes[0]
        colours = []
        for art in ax.get_children():  # in drawing order (same zorder: order of creation)
            ec = getattr(art, "get_edgecolor", None)
            if type(art).__name__ in ("QuadContourSet", "ContourSet", "PathCollection") and ec is not None:
                e = np.atleast_2d(ec())
                if len(e) and e.shape[1] == 4:
                    colours.append(tuple(np.round(e[0], 3)))
        lwr, coop = tuple(np.round(to_rgba(LWR_COLOR), 3)), tuple(np.round(to_rgba(COOP_COLOR), 3))
        assert lwr in colours and coop in colours
        assert max(i for i, c in enumerate(colours) if c == lwr) > max(i for i, c in enumerate(colours) if c == coop)
