"""The refined limit checked at fresh points: the claim, the safe limit, and a failure said plainly.

Truths from outside the code: the closed-form limits of ``refine_backend``
(a kinked maximum whose limit is the smaller of two roots; a bump whose first
crossing jumps when the bump passes the target), found here by a dense scan and
brentq on the closed form itself, and the binomial distribution of scipy.stats.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from scipy import optimize, stats

from doe.cli import main
from refine_backend import A_HI, A_LO, dip, max2, max2_limit, mech_accel, mech_brake, ripple
from refine_cases import study_text
from surrogate import verification as ver

REFINE = "\n[refine]\nbudget = 150\nbatch = 12\n"


def first_crossing(fn, target=120.0, lo=A_LO, hi=A_HI, n=4001, scan=None):
    """The first-crossing limit of a closed form: a dense scan, then brentq in the bracket.

    ``scan``, if given, is the same closed form over an array of accelerations (NumPy): the scan's
    values at once; brentq always solves ``fn`` itself (a bracket the two disagreed on would raise).
    """
    a = np.linspace(lo, hi, n)
    if scan is None:
        y = np.array([fn(x) for x in a])
    else:
        y = np.asarray(scan(a), float)
        # the array form is the closed form: equal to it at every 500th point of the scan
        assert np.allclose(y[::500], [fn(x) for x in a[::500]], rtol=0.0, atol=1e-9)
    if y[0] > target:
        return math.nan
    bad = np.flatnonzero(y > target)
    if not bad.size:
        return hi
    k = bad[0]
    return optimize.brentq(lambda x: fn(x) - target, a[k - 1], a[k], xtol=1e-13)


def band_width(fn, start, target=120.0, hi=A_HI, n=4001):
    """Length of the infeasible band that starts at the first crossing ``start``."""
    a = np.linspace(start, hi, n)
    ok = np.array([fn(x) <= target for x in a[1:]])
    return float(a[1:][ok][0] - start) if ok.any() else hi - start


# -- the claim ---------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 5, 25, 59, 200])
def test_the_claim_of_n_points_all_within_is_the_closed_form(n):
    assert ver.share_lower_bound(n, n) == pytest.approx(0.05 ** (1 / n), rel=1e-15)


@pytest.mark.parametrize("k, n", [(1, 3), (20, 25), (24, 25), (50, 59), (180, 200)])
def test_the_claim_of_k_of_n_is_the_one_sided_clopper_pearson_bound(k, n):
    """At the bound p, seeing k or more of n is exactly as likely as the 5 % the claim allows."""
    p = ver.share_lower_bound(k, n)
    assert stats.binom.sf(k - 1, n, p) == pytest.approx(0.05, rel=1e-9)
    assert ver.share_lower_bound(k, n) < ver.share_lower_bound(k + 1, n) if k < n else True


def test_the_published_figures_of_the_claim():
    assert ver.share_lower_bound(25, 25) == pytest.approx(0.887, abs=5e-4)
    assert ver.share_lower_bound(59, 59) == pytest.approx(0.95, abs=5e-4)
    assert ver.share_lower_bound(0, 25) == 0.0 and ver.share_lower_bound(0, 0) == 0.0


def test_the_safe_margin_puts_every_checked_limit_on_the_safe_side():
    nominal = np.array([1.0, 1.2, 0.9, 1.5])
    truth = np.array([0.98, 1.21, 0.85, 1.5])
    m = ver.safe_margin(nominal, truth, "upper", resolution=1e-4)
    safe = ver.safe_value(nominal, m, "upper")
    assert (safe <= truth).all()
    # the smallest such margin: the worst point (0.9 against 0.85) is just covered
    assert m == pytest.approx((0.9 - 0.85) / 0.9 + 1e-4)
    lower = ver.safe_margin(nominal, truth, "lower")
    assert (ver.safe_value(nominal, lower, "lower") >= truth).all()


# -- refined studies of closed forms ---------------------------------------------------------------
def _study(tmp_path, shape="max2", tail=REFINE, model_extra="", friction_high=30.0, mass=(25.0, 35.0)):
    p = tmp_path / "s.toml"
    text = study_text(shape=shape, friction_high=friction_high, validation=10, tail=tail,
                      model_extra=model_extra)
    p.write_text(text.replace("low = 25.0\nhigh = 35.0", f"low = {mass[0]}\nhigh = {mass[1]}"))
    return p


def test_a_kinked_limit_is_verified_at_fresh_points_and_its_safe_limit_is_safe(tmp_path, capsys):
    study = _study(tmp_path)
    out = tmp_path / "a"
    assert main(["run", str(study), "--out", str(out), "--quiet", "--no-report"]) == 0
    fresh = pd.read_csv(out / "verify.csv")
    assert len(fresh) == 25
    exact = np.array([max2_limit(f, m) for f, m in zip(fresh.friction, fresh.mass)])
    # the simulator's first crossing at the fresh points is the closed form's, to its stated tolerance
    assert np.all(np.abs(fresh.simulator_limit - exact) <= fresh.simulator_tolerance)
    assert (fresh.simulator_tolerance <= 0.1 * 0.01 * fresh.simulator_limit).all()
    # fresh: none of them is a training run or a grid point
    train = pd.concat([pd.read_csv(out / "results.csv"), pd.read_csv(out / "validation.csv")])
    grid = pd.read_csv(out / "limits.csv")
    for table in (train, grid):
        pairs = set(zip(table.friction.round(9), table.mass.round(9)))
        assert not pairs & set(zip(fresh.friction.round(9), fresh.mass.round(9)))
    doc = json.loads((out / "surrogate.json").read_text())["verification"]
    assert doc["status"] == "verified" and doc["n_counted"] == len(fresh)
    assert doc["share_lower_bound"] == pytest.approx(0.05 ** (1 / len(fresh)))
    err = np.abs(fresh.nominal_limit - exact) / exact
    assert doc["max_rel_error"] == pytest.approx(err.max(), rel=1e-6) and err.max() <= 0.01
    # the safe limit is below the exact limit at every point the simulator checked
    grid_exact = np.array([max2_limit(f, m) for f, m in zip(grid.friction, grid.mass)])
    safe_grid = ver.safe_value(grid.nominal_limit.to_numpy(), doc["safe_margin"], "upper")
    assert (fresh.safe_limit <= exact).all() and (safe_grid <= grid_exact).all()
    # the answer says so, in the terminal and in the API
    text = capsys.readouterr().out
    assert "answer: acceleration limit" in text and "verified: with 95% confidence" in text
    import surrogate

    lim = surrogate.load(out / "surrogate.json").limit(friction=17.5, mass=30.0)
    assert lim.verification == "verified" and lim.safe < lim.value <= max2_limit(17.5, 30.0) * 1.01


def test_a_limit_that_jumps_is_found_exactly_by_the_simulator_check(tmp_path):
    """The bump's first crossing jumps from its left edge to the far crossing where the bump falls
    below the target: the simulator's root finder must follow the first-crossing rule there, at the
    fresh points, on the grid and on both sides of the refined limit's jumps."""
    study = _study(tmp_path, shape="dip", tail="\n[refine]\nbudget = 60\nbatch = 12\nverify = 12\n",
                   friction_high=15.0, mass=(12.0, 30.0))
    out = tmp_path / "a"
    code = main(["run", str(study), "--out", str(out), "--quiet", "--no-report"])
    assert code in (0, 3)
    from doe.refine import CHECK_SCAN

    spacing = (A_HI - A_LO) / (CHECK_SCAN - 1)
    compared = 0
    # verify_jumps.csv: the points on both sides of the jumps of the refined limit
    jumps = pd.read_csv(out / "verify_jumps.csv")
    assert len(jumps) >= 2 and len(jumps) % 2 == 0
    doc = json.loads((out / "surrogate.json").read_text())["verification"]
    assert doc["jumps"]["n_points"] == len(jumps)
    for name in ("verify.csv", "limits.csv", "verify_jumps.csv"):
        t = pd.read_csv(out / name)
        for f, m, lim, tol in zip(t.friction, t.mass, t.simulator_limit, t.simulator_tolerance):
            fn = lambda a, f=f, m=m: dip(f, m, a)  # noqa: E731
            exact = first_crossing(fn)
            if exact < A_HI and band_width(fn, exact) < spacing:
                continue  # a band narrower than the check's scan spacing can go unseen (documented)
            assert abs(lim - exact) <= tol + 1e-12, (name, f, m)
            compared += 1
    assert compared >= 10
    # the limit really jumps across the region (the bump's edge near 1.2, the far crossing near 1.9)
    f = 10.0
    lims = [first_crossing(lambda a, m=m: dip(f, m, a)) for m in np.linspace(12.0, 30.0, 73)]
    assert max(np.abs(np.diff(lims))) > 0.3
    # the report says it beside the refined limit, and shows the points
    from doe.report import build_report

    page = build_report(out).read_text()
    assert "Beside the limit&#x27;s jumps (verify_jumps.csv): " in page
    table = page[page.index('<table id="limit-jumps">'):]
    assert table[:table.index("</table>")].count("<tr>") == len(jumps) + 1  # the header row and one per point


def test_a_refinement_that_cannot_reach_its_tolerance_exits_3_and_says_unverified(tmp_path, capsys):
    study = _study(tmp_path, tail="\n[refine]\nkind = \"quadratic\"\nbudget = 0\nverify = 10\n")
    out = tmp_path / "a"
    assert main(["run", str(study), "--out", str(out), "--quiet"]) == 3
    err = capsys.readouterr().err
    warned = [line for line in err.splitlines() if "not verified" in line]
    assert len(warned) == 1 and "exit code 3" in warned[0] and "Traceback" not in err
    doc = json.loads((out / "surrogate.json").read_text())["verification"]
    assert doc["status"] == "unverified" and doc["stop"] == "budget"
    # everything is written all the same
    for name in ("results.csv", "limits.csv", "verify.csv", "refine.csv", "report.html"):
        assert (out / name).is_file(), name
    page = (out / "report.html").read_text()
    assert 'id="summary-verification"' in page and "Unverified" in page
    # every answer of it carries the status, and the terminal warns in one line
    assert main(["limit", str(out / "surrogate.json"), "--set", "friction=17.5", "--set", "mass=30",
                 "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["verification"]["status"] == "unverified"
    assert len(captured.err.strip().splitlines()) == 1 and captured.err.startswith("warning:")
    import surrogate

    rs = surrogate.load(out / "surrogate.json")
    assert rs.adequacy.startswith("NOT adequate") and "unverified" in rs.adequacy
    assert rs.limit(friction=17.5, mass=30.0).verification == "unverified"


def test_the_safe_limit_holds_on_a_noisy_response_where_the_nominal_one_does_not(tmp_path):
    """A ripple of 1.5 N the surrogate cannot follow: the nominal limit is unsafe at some points,
    the safe one at none of the checked points, and at fresh random points no more often than its
    claim allows (at most 1 - 0.05^(1/n) of the region)."""
    noise = 1.5
    study = _study(tmp_path, tail="\n[refine]\nbudget = 60\nbatch = 12\nverify = 25\n",
                   model_extra=f"noise = {noise}")
    out = tmp_path / "a"
    assert main(["run", str(study), "--out", str(out), "--quiet", "--no-report"]) in (0, 3)

    def exact(f, m):
        # the scan of 20001 points over NumPy arrays: max2 and ripple, written for arrays
        return first_crossing(lambda a: max2(f, m, a) + noise * ripple(f, m, a), n=20001,
                              scan=lambda a: (np.maximum(mech_accel(f, m, a), mech_brake(f, m, a))
                                              + noise * np.sin(97.0 * a + 13.0 * f + 7.0 * m)))

    import surrogate

    rs = surrogate.load(out / "surrogate.json")
    checked = pd.concat([pd.read_csv(out / "verify.csv"), pd.read_csv(out / "limits.csv")])
    truth = np.array([exact(f, m) for f, m in zip(checked.friction, checked.mass)])
    lim = rs.limit(friction=checked.friction.to_numpy(), mass=checked.mass.to_numpy())
    assert (lim.safe <= truth + 1e-12).all()
    assert (lim.value > truth).any()  # the noise makes the nominal limit unsafe somewhere
    rng = np.random.default_rng(7)
    f, m = rng.uniform(5.0, 30.0, 150), rng.uniform(25.0, 35.0, 150)
    new = rs.limit(friction=f, mass=m)
    truth = np.array([exact(a, b) for a, b in zip(f, m)])
    unsafe = np.mean(new.safe > truth)
    assert unsafe <= 1 - 0.05 ** (1 / 25)


@pytest.mark.parametrize("n", [10, 25])
def test_an_all_feasible_answer_agreed_at_every_fresh_point_is_verified_with_its_own_claim(n):
    """No fresh point has a limit inside the range and the surrogate agrees at all of them.

    What is verified is the answer "the whole range meets the target", with the claim of
    n successes in n draws, 0.05^(1/n); it must not count towards a limit's claim.
    """
    end = np.full(n, 2.0)
    rec = ver.summarise(side="upper", tolerance=0.01, nominal_fresh=end, truth_fresh=end,
                        counted=np.zeros(n, bool), status_ok=np.ones(n, bool),
                        nominal_checked=end, truth_checked=end, resolution=1e-4, reached=True,
                        against="test")
    assert rec["status"] == ver.VERIFIED and rec["n_counted"] == 0 and rec["n_all_feasible"] == n
    assert f"{0.05 ** (1 / n):.1%}" in rec["claim"] and "no limit inside the range" in rec["claim"]
    assert rec["share_lower_bound"] == 0.0  # the limit's claim stays empty
    disagree = np.ones(n, bool)
    disagree[0] = False  # one point where the surrogate puts a limit inside the range
    rec = ver.summarise(side="upper", tolerance=0.01, nominal_fresh=end, truth_fresh=end,
                        counted=np.zeros(n, bool), status_ok=disagree, nominal_checked=end,
                        truth_checked=end, resolution=1e-4, reached=True, against="test")
    assert rec["status"] == ver.UNVERIFIED
