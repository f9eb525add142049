"""Notebook use: to_frame() of results, _repr_html_ (escaped), and at= for any factor name."""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest

import surrogate
from surrogate.errors import SurrogateError
from surrogate_cases import HOBM_CODING, face_centred_ccd, hobm_effort


@pytest.fixture(scope="module")
def hobm_fit():
    """The HOBM-like CCD surface with every unit given (the response in N)."""
    d = face_centred_ccd(HOBM_CODING, centre=3)
    d["peak_force"] = hobm_effort(d.friction, d.mass, d.acceleration)
    return surrogate.fit(d, list(HOBM_CODING), "peak_force", coding=HOBM_CODING, response_unit="N",
                         units={"friction": "N*m*s/rad", "mass": "kg", "acceleration": "m/s^2"})


def _grid3(names, coding, f):
    pts = np.array(list(itertools.product((-1.0, 0.0, 1.0), repeat=3)))
    lo = np.array([coding[n][0] for n in names])
    hi = np.array([coding[n][1] for n in names])
    d = pd.DataFrame((lo + hi) / 2 + (hi - lo) / 2 * pts, columns=names)
    d["y"] = f(*(d[n] for n in names))
    return d


@pytest.fixture(scope="module")
def hostile():
    """Factors named like the inversion methods' own keywords; y = n + 2 t + 3 c exactly."""
    names = ["name", "target", "confidence"]
    coding = {n: (0.0, 2.0) for n in names}
    d = _grid3(names, coding, lambda a, b, c: a + 2 * b + 3 * c)
    return surrogate.fit(d, names, "y", coding=coding, units={"name": "m", "target": "s", "confidence": "kg"})


def test_at_reaches_factors_named_like_keywords(hostile):
    # y <= 10 at name = 1, target = 2: 3 c <= 5, so c = 5/3 (analytic)
    lim = hostile.limit("confidence", 10.0, at={"name": 1.0, "target": 2.0})
    assert lim.status == "inside"
    np.testing.assert_allclose(lim.value, 5.0 / 3.0, rtol=1e-12)
    # the solve factor may itself be called "target"; target= is still the threshold
    lim = hostile.limit("target", 6.0, at={"name": 1.0, "confidence": 1.0})
    np.testing.assert_allclose(lim.value, 1.0, rtol=1e-12)  # 1 + 2 t + 3 = 6
    win = hostile.window("name", 8.0, at={"target": 1.0, "confidence": 1.0})  # n <= 3: all of [0, 2]
    assert win.status == "all_feasible" and win.intervals == ((0.0, 2.0),)
    opt = hostile.optimum("confidence", at={"name": 0.5, "target": 0.5})
    assert opt.value == 0.0 and opt.status == "boundary"
    g = hostile.limit_grid("confidence", target=10.0, at={"name": [1.0], "target": [2.0]})
    np.testing.assert_allclose(g["limit"], [5.0 / 3.0], rtol=1e-12)


def test_at_is_checked(hobm_fit):
    with pytest.raises(SurrogateError, match="'mass' is given both in at= and as a keyword"):
        hobm_fit.limit("acceleration", 120.0, at={"mass": 30.0}, mass=30.0, friction=10.0)
    with pytest.raises(SurrogateError, match="at must map factor -> value"):
        hobm_fit.limit("acceleration", 120.0, at=[30.0, 10.0])
    both = hobm_fit.limit("acceleration", 120.0, at={"mass": 30.0}, friction=10.0)
    kw = hobm_fit.limit("acceleration", 120.0, mass=30.0, friction=10.0)
    assert (both.value, both.predicted, both.status) == (kw.value, kw.predicted, kw.status)


def test_cli_sets_a_factor_named_target(tmp_path, hostile, capsys):
    from doe.cli import main

    path = tmp_path / "s.json"
    hostile.save(path)
    assert main(["limit", str(path), "--solve", "confidence", "--target", "10", "--set", "name=1",
                 "--set", "target=2"]) == 0
    assert f"value:     {5.0 / 3.0:.4g} kg" in capsys.readouterr().out  # 4 significant digits by default


def test_limit_to_frame_rows_are_the_result_arrays(hobm_fit):
    F = np.array([2.0, 8.0, 14.0])
    M = np.array([[15.0], [30.0], [45.0], [60.0]])  # 60 kg is outside: extrapolation rows
    res = hobm_fit.limit("acceleration", 120.0, friction=F, mass=M, confidence=0.9)
    df = res.to_frame()
    assert list(df.columns) == ["friction [N*m*s/rad]", "mass [kg]", "target [N]", "limit [m/s^2]",
                                "predicted [N]", "status", "reason", "outcome", "bound [N]", "safe [m/s^2]",
                                "verification"]
    # never checked against a simulator: no safe limit, and the answer says unverified
    assert df["safe [m/s^2]"].isna().all() and (df["verification"] == "unverified").all()
    assert len(df) == res.value.size == 12
    np.testing.assert_array_equal(df["limit [m/s^2]"], res.value.ravel())
    np.testing.assert_array_equal(df["predicted [N]"], res.predicted.ravel())
    np.testing.assert_array_equal(df["bound [N]"], res.bound.ravel())
    np.testing.assert_array_equal(df["status"], res.status.ravel())
    np.testing.assert_array_equal(df["friction [N*m*s/rad]"], np.broadcast_to(F, (4, 3)).ravel())
    np.testing.assert_array_equal(df["mass [kg]"], np.broadcast_to(M, (4, 3)).ravel())
    assert (df["status"] == "extrapolation").sum() == 3
    # each row is the scalar answer at its point
    for _, row in df.iterrows():
        one = hobm_fit.limit("acceleration", 120.0, friction=row["friction [N*m*s/rad]"],
                             mass=row["mass [kg]"], confidence=0.9)
        assert one.value == row["limit [m/s^2]"] or (np.isnan(one.value) and np.isnan(row["limit [m/s^2]"]))
    plain = res.to_frame(units=False)
    assert list(plain.columns)[:4] == ["friction", "mass", "target", "limit"]
    assert plain.attrs["units"]["limit"] == "m/s^2" and plain.attrs["solve"] == "acceleration"


def test_scalar_window_and_optimum_frames(hobm_fit):
    lim = hobm_fit.limit("acceleration", 120.0, friction=10.0, mass=30.0)
    df = lim.to_frame()
    assert len(df) == 1 and df["limit [m/s^2]"].iloc[0] == lim.value and df["status"].iloc[0] == lim.status
    assert "bound [N]" not in df.columns  # no confidence asked
    win = hobm_fit.window("friction", 120.0, mass=30.0, acceleration=[1.0, 1.5, 2.5])
    wf = win.to_frame()
    np.testing.assert_array_equal(wf[["low_1 [N*m*s/rad]", "high_1 [N*m*s/rad]"]].to_numpy(), win.intervals[:, 0])
    np.testing.assert_array_equal(wf[["low_2 [N*m*s/rad]", "high_2 [N*m*s/rad]"]].to_numpy(), win.intervals[:, 1])
    np.testing.assert_array_equal(wf["n_intervals"], win.n_intervals)
    one = hobm_fit.window("friction", 120.0, mass=30.0, acceleration=1.5).to_frame()
    assert (one["low_1 [N*m*s/rad]"].iloc[0], one["high_1 [N*m*s/rad]"].iloc[0]) == \
        hobm_fit.window("friction", 120.0, mass=30.0, acceleration=1.5).intervals[0]
    opt = hobm_fit.optimum("friction", mass=[20.0, 40.0], acceleration=1.5)
    of = opt.to_frame()
    np.testing.assert_array_equal(of["optimum [N*m*s/rad]"], opt.value)
    np.testing.assert_array_equal(of["predicted [N]"], opt.predicted)


def test_limit_grid_with_unit_headers(hobm_fit):
    g = hobm_fit.limit_grid("acceleration", target=120.0, levels=3, confidence=0.9)
    gu = hobm_fit.limit_grid("acceleration", target=120.0, levels=3, confidence=0.9, units=True)
    assert list(gu.columns) == ["friction [N*m*s/rad]", "mass [kg]", "limit [m/s^2]", "predicted [N]",
                                "status", "limit_conservative [m/s^2]", "bound [N]", "status_conservative"]
    pd.testing.assert_frame_equal(gu.set_axis(g.columns, axis=1), g)
    assert "<table" in gu._repr_html_() and gu.attrs["target"] == 120.0


PAYLOAD = "<script>alert(1)</script>"


def test_html_views_escape_every_name(tmp_path):
    names = [PAYLOAD, "b&c", "d"]
    coding = {n: (0.0, 1.0) for n in names}
    d = _grid3(names, coding, lambda a, b, c: 1 + a + b * b + c)
    d = d.rename(columns={"y": "y<img src=x onerror=alert(2)>"})
    rs = surrogate.fit(d, names, "y<img src=x onerror=alert(2)>", coding=coding,
                       units={PAYLOAD: "<b>u</b>", "b&c": "m", "d": "s"}, response_unit="<i>N</i>",
                       study_hash="<svg onload=alert(3)>", target=2.5, solve="d")
    pages = [rs._repr_html_(), rs.limit(at={PAYLOAD: 0.5, "b&c": 0.5})._repr_html_(),
             rs.limit(at={PAYLOAD: [0.1, 0.9], "b&c": 0.5})._repr_html_(),
             rs.window(at={PAYLOAD: 0.5, "b&c": 0.5})._repr_html_(),
             rs.optimum(at={PAYLOAD: 0.5, "b&c": [0.2, 0.4]})._repr_html_()]
    for page in pages:
        for bad in ("<script", "<img", "<svg", "<b>u", "<i>N"):
            assert bad not in page
        assert "&lt;script&gt;" in page
    assert "&lt;svg onload=alert(3)&gt;" in pages[0] and "Adequacy" in pages[0]
    assert "largest d with" in pages[0]  # the stored question


def test_html_of_a_gp_shows_its_statistics():
    rng = np.random.default_rng(0)
    d = pd.DataFrame({"x": rng.uniform(0, 1, 12), "z": rng.uniform(0, 1, 12)})
    d["y"] = np.sin(3 * d.x) + d.z
    gp = surrogate.fit(d, ["x", "z"], "y", kind="gp", coding={"x": (0, 1), "z": (0, 1)}, restarts=0,
                       response_unit="N")
    page = gp._repr_html_()
    assert "leave-one-out RMSE [N]" in page and "kind &#x27;gp&#x27;" in page
    assert f"{gp.stats['loo_rmse']:.6g}" in page


def test_limit_grid_refuses_a_factor_named_like_its_columns():
    names = ["limit", "b", "c"]
    coding = {n: (0.0, 1.0) for n in names}
    rs = surrogate.fit(_grid3(names, coding, lambda a, b, c: a + b + c), names, "y", coding=coding)
    with pytest.raises(SurrogateError, match="factor 'limit' has the name of a limit_grid column"):
        rs.limit_grid("c", target=2.0)
    # the result's own table keeps both: the factor first, the answer after (positional)
    df = rs.limit("c", 2.0, at={"limit": [0.2, 0.4], "b": 0.5}).to_frame(units=False)
    assert list(df.columns[:2]) == ["limit", "b"] and df.columns[3] == "limit"
    np.testing.assert_array_equal(df.iloc[:, 0], [0.2, 0.4])
    np.testing.assert_allclose(df.iloc[:, 3], [1.0, 1.0])  # 0.2 + 0.5 + c = 2 -> c = 1.3 > 1: all of [0, 1]


def _balanced(page: str) -> list[str]:
    """Tags left open or closed twice by the HTML parser of the standard library (empty: balanced)."""
    from html.parser import HTMLParser

    stack, bad = [], []
    void = {"br", "hr", "img", "meta", "link", "input"}

    class P(HTMLParser):
        def handle_starttag(self, tag, attrs):
            if tag not in void:
                stack.append(tag)

        def handle_endtag(self, tag):
            if not stack or stack.pop() != tag:
                bad.append(tag)

    P().feed(page)
    return bad + stack


def test_html_views_are_styled_inline_and_self_contained(hobm_fit):
    lim = hobm_fit.limit("acceleration", 120.0, friction=np.linspace(0, 20, 7), mass=[[20.0], [30.0], [40.0], [50.0]])
    pages = [hobm_fit._repr_html_(), hobm_fit.limit("acceleration", 120.0, friction=10.0, mass=30.0)._repr_html_(),
             lim._repr_html_(), hobm_fit.window("friction", 120.0, mass=30.0, acceleration=1.5)._repr_html_()]
    for page in pages:
        assert _balanced(page) == []
        assert "style=" in page and "border-collapse:collapse" in page
        for outside in ("http:", "https:", "//", "<link", "<script", "<style", "url(", "@import", "<img"):
            assert outside not in page, outside
    # the surrogate's factor table: one row per factor with its range and unit
    for f in hobm_fit.factors:
        lo, hi = hobm_fit.coding[f]
        assert f">{f}</td>" in pages[0] and f">{lo:.6g}</td>" in pages[0] and f">{hi:.6g}</td>" in pages[0]
    # 28 query points: the first and last 10 rows and a line for the 8 left out
    assert "8 more rows" in pages[2] and pages[2].count("<tr>") == 1 + 20 + 1
    first = lim.value.ravel()[0]
    assert np.isfinite(first) and f">{first:.6g}</td>" in pages[2]
