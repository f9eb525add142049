"""The report's limit-grid, optimum and canonical tables against the known quadratic, solved here.

The folder's responses are the known coded quadratic BETA without noise, so the
fitted surface is that quadratic and every number in these tables has a closed
form: the largest root in acceleration of BETA = target, the vertex of the
(convex) parabola in friction, the roots bounding the feasible window, and
the stationary point and eigenvalues of the full quadratic.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from htmltables import frame, number
from report_folders import BETA, FACTORS, TARGET, fit_surrogate, make_ccd_folder

(_, _, FLO, FHI), (_, _, MLO, MHI), (_, _, ALO, AHI) = FACTORS


def code(v, lo, hi):
    return (v - 0.5 * (lo + hi)) / (0.5 * (hi - lo))


def natural(x, lo, hi):
    return 0.5 * (lo + hi) + x * 0.5 * (hi - lo)


def y(f, m, a):
    b = BETA
    return (b["1"] + b["f"] * f + b["m"] * m + b["a"] * a + b["fm"] * f * m + b["ma"] * m * a + b["fa"] * f * a
            + b["ff"] * f * f + b["mm"] * m * m + b["aa"] * a * a)


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    from doe.report import build_report

    folder = make_ccd_folder(tmp_path_factory.mktemp("exact") / "ccd", noise=0.0)
    fit_surrogate(folder)
    return build_report(folder).read_text()


def _col(df, start):
    (name,) = [c for c in df.columns if c.startswith(start)]
    return df[name]


def test_limit_grid_is_the_largest_root_of_the_quadratic_at_the_target(page):
    grid = frame(page, "limit-grid")
    assert len(grid) >= 9
    assert set(_col(grid, "friction").map(number)) >= {FLO, FHI}
    a_grid = np.linspace(-1, 1, 20001)
    statuses = set()
    for _, row in grid.iterrows():
        f = code(number(_col(grid, "friction")[_]), FLO, FHI)
        m = code(number(_col(grid, "mass")[_]), MLO, MHI)
        value, predicted, status = number(row.iloc[2]), number(row.iloc[3]), row["status"]
        feasible = y(f, m, a_grid) <= TARGET
        b = BETA
        roots = np.roots([b["aa"], b["a"] + b["ma"] * m + b["fa"] * f,
                          b["1"] + b["f"] * f + b["m"] * m + b["fm"] * f * m + b["ff"] * f * f + b["mm"] * m * m
                          - TARGET])
        inside = [r.real for r in roots if abs(r.imag) < 1e-12 and -1 < r.real < 1]
        if feasible.all():
            want_status, want = "all_feasible", AHI
            assert predicted == pytest.approx(y(f, m, 1.0), rel=1e-5)
        elif not feasible.any():
            want_status, want = "none_feasible", np.nan
        else:
            want_status, want = "inside", natural(max(inside), ALO, AHI)
            assert predicted == pytest.approx(TARGET, rel=1e-5)
        statuses.add(want_status)
        assert status == want_status, row.to_dict()
        np.testing.assert_allclose(value, want, rtol=1e-5, equal_nan=True)
    assert {"inside", "all_feasible"} <= statuses  # both kinds of row are checked


def _window(m, a):
    """Feasible coded friction interval at coded m, a (the parabola in f is convex)."""
    b = BETA
    coef = [b["ff"], b["f"] + b["fm"] * m + b["fa"] * a,
            b["1"] + b["m"] * m + b["a"] * a + b["ma"] * m * a + b["mm"] * m * m + b["aa"] * a * a - TARGET]
    disc = coef[1] ** 2 - 4 * coef[0] * coef[2]
    if disc <= 0:
        return None
    r1, r2 = sorted(np.roots(coef).real)
    lo, hi = max(r1, -1.0), min(r2, 1.0)
    return (lo, hi) if lo < hi else None


def test_optimum_table_is_the_vertex_and_the_window_the_roots(page):
    table = frame(page, "optimum")
    assert len(table) == 3
    kinds = set()
    for i, row in table.iterrows():
        m = code(number(_col(table, "mass")[i]), MLO, MHI)
        a = code(number(_col(table, "acceleration")[i]), ALO, AHI)
        b = BETA
        vertex = float(np.clip(-(b["f"] + b["fm"] * m + b["fa"] * a) / (2 * b["ff"]), -1, 1))
        assert number(_col(table, "optimal friction")[i]) == pytest.approx(natural(vertex, FLO, FHI), rel=1e-5)
        assert number(_col(table, "predicted")[i]) == pytest.approx(y(vertex, m, a), rel=1e-5)
        win = _window(m, a)
        text = _col(table, "feasible friction window")[i]
        if win is None:
            assert text == "none"
            kinds.add("none")
        else:
            got = [float(x) for x in text.split(" – ")]
            np.testing.assert_allclose(got, [natural(w, FLO, FHI) for w in win], rtol=1e-5)
            kinds.add("all" if win == (-1.0, 1.0) else "part")
    assert kinds == {"none", "all", "part"}


def test_canonical_table_is_the_stationary_point_and_eigenvalues_of_the_quadratic(page):
    b = BETA
    Bm = np.array([[b["ff"], b["fm"] / 2, b["fa"] / 2],
                   [b["fm"] / 2, b["mm"], b["ma"] / 2],
                   [b["fa"] / 2, b["ma"] / 2, b["aa"]]])
    lin = np.array([b["f"], b["m"], b["a"]])
    xs = -0.5 * np.linalg.solve(Bm, lin)
    lam, vec = np.linalg.eigh(Bm)

    can = frame(page, "canonical").set_index("factor")
    names = ("friction", "mass", "acceleration")
    np.testing.assert_allclose([number(can.loc[n, "stationary point (coded)"]) for n in names], xs, rtol=1e-5)
    np.testing.assert_allclose([number(can.loc[n, "stationary point (natural)"]) for n in names],
                               [natural(xs[0], FLO, FHI), natural(xs[1], MLO, MHI), natural(xs[2], ALO, AHI)],
                               rtol=1e-5)
    eig = frame(page, "eigenvectors").set_index("factor")
    got = [float(c.split("=")[1]) for c in eig.columns]
    np.testing.assert_allclose(sorted(got), sorted(lam), rtol=1e-4)
    # each column is the unit eigenvector of its eigenvalue, up to sign
    for col, value in zip(eig.columns, got):
        v = np.array([number(eig.loc[n, col]) for n in names])
        k = int(np.argmin(np.abs(lam - value)))
        assert abs(abs(v @ vec[:, k]) - 1.0) < 1e-4
    kind = "a saddle point" if lam.min() < 0 < lam.max() else "a minimum" if lam.min() > 0 else "a maximum"
    sentence = re.search(r"The quadratic's stationary point is ([^<]*)\.", page).group(1)
    assert sentence.startswith(kind)
    assert ("inside the design region" in sentence) == bool(np.all(np.abs(xs) <= 1))
    pred = float(re.search(r"predicted response there (-?[\d.e+-]+)", sentence).group(1))
    assert pred == pytest.approx(y(*xs), rel=1e-4)
