"""doe.limits held to its documented rules on the closed-form dip, one function at a time.

The rules come from the module's docstring: a hint's bracket ``hint -/+ hint_width``
is simulated with the scan values before it and nothing beyond it when it brackets
the crossing; a response equal to the target is feasible; brentq's ``xtol`` is a
fraction of the range; the limit runs are stored as kind ``"limit"`` without
per-run progress; ``limit_checks`` reports per point, hands out and reuses truths.
Each expectation is worked out here from the closed form (``refine_backend.dip``)
or from the rule itself, never read back from the code.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import brentq

from doe.limits import (XTOL, grid_verification, limit_checks, point_key, surrogate_limits, true_limit,
                        true_limits)
from refine_backend import A_HI, A_LO, dip
from refine_cases import campaign, study_text
from test_limit_tables import _plane_limit, _plane_surrogate

POINTS = [{"friction": 10.0, "mass": 30.0}, {"friction": 5.0, "mass": 25.0},
          {"friction": 15.0, "mass": 35.0}]
RANGE = A_HI - A_LO
SCAN = [A_LO + RANGE * i / 8 for i in range(9)]  # the 9 evenly spaced scan values, ends included


def crossing(f, m, target=120.0):
    g = lambda a: dip(f, m, a) - target  # noqa: E731
    return brentq(g, A_LO, 1.4 + 0.01 * (f - 10.0), xtol=1e-14)


def recorded(camp):
    """Wrap ``camp.ensure``: every (params, kind, quiet, run) it is asked for and answers."""
    calls = []
    ensure = camp.ensure

    def spy(pts, kind, **kw):
        runs = ensure(pts, kind, **kw)
        calls.extend((p, kind, kw.get("quiet", False), runs) for p in pts)
        return runs

    camp.ensure = spy
    return calls


def simulated(calls, point):
    """The acceleration values simulated at one point of the other factors, sorted."""
    return sorted({p["acceleration"] for p, *_ in calls
                   if p["friction"] == point["friction"] and p["payload_mass"] == point["mass"]})


def test_a_good_hint_is_bracketed_without_the_rest_of_the_range(tmp_path):
    (tmp_path / "s.toml").write_text(study_text())
    hints = [crossing(p["friction"], p["mass"]) for p in POINTS]
    with campaign(tmp_path / "s.toml", tmp_path / "out") as (plan, camp):
        calls = recorded(camp)
        rows = true_limits(plan, camp, POINTS, hints=hints)
    for p, h, r in zip(POINTS, hints, rows):
        xs = simulated(calls, p)
        lo, hi = h - 0.02 * RANGE, h + 0.02 * RANGE
        assert r["true_limit"] == pytest.approx(h, abs=1e-5)
        assert lo == pytest.approx(min(x for x in xs if x > max(s for s in SCAN if s < lo)))
        assert max(xs) == pytest.approx(hi)  # nothing beyond the bracket
        assert [x for x in xs if x < lo] == [s for s in SCAN if s < lo]  # the scan before it, all of it
        assert r["evaluations"] == len(xs)


def test_a_hint_below_the_limit_scans_on_from_its_bracket(tmp_path):
    (tmp_path / "s.toml").write_text(study_text())
    p = POINTS[0]
    h = SCAN[2]  # 1.125 m/s^2, feasible, well below the crossing near 1.3
    with campaign(tmp_path / "s.toml", tmp_path / "out") as (plan, camp):
        calls = recorded(camp)
        (r,) = true_limits(plan, camp, [p], hints=[h])
    xs = simulated(calls, p)
    assert r["true_status"] == "inside"
    assert r["true_limit"] == pytest.approx(crossing(p["friction"], p["mass"]), abs=1e-5)
    # the bracket's ends and the scan values outside it (the rest of the scan in one round);
    # the scan value inside the feasible bracket is covered by its ends
    lo, hi = h - 0.02 * RANGE, h + 0.02 * RANGE
    assert [s for s in SCAN if s in xs] == [s for s in SCAN if s < lo or s > hi]
    assert any(x == pytest.approx(lo) for x in xs) and any(x == pytest.approx(hi) for x in xs)


def test_a_hint_beyond_the_range_never_simulates_outside_it(tmp_path):
    (tmp_path / "s.toml").write_text(study_text())
    with campaign(tmp_path / "s.toml", tmp_path / "out") as (plan, camp):
        calls = recorded(camp)
        rows = true_limits(plan, camp, POINTS, hints=[10.0, -4.0, 3.2])
    for p, r in zip(POINTS, rows):
        assert r["true_limit"] == pytest.approx(crossing(p["friction"], p["mass"]), abs=1e-5)
        xs = simulated(calls, p)
        assert A_LO <= min(xs) and max(xs) <= A_HI


def test_hint_widths_one_per_point(tmp_path):
    (tmp_path / "s.toml").write_text(study_text())
    hints = [crossing(p["friction"], p["mass"]) for p in POINTS]
    widths = [0.01, 0.03, 0.05]
    with campaign(tmp_path / "s.toml", tmp_path / "out") as (plan, camp):
        calls = recorded(camp)
        rows = true_limits(plan, camp, POINTS, hints=hints, hint_width=widths)
    for p, h, w, r in zip(POINTS, hints, widths, rows):
        xs = simulated(calls, p)
        assert max(xs) == pytest.approx(h + w * RANGE)
        assert any(x == pytest.approx(h - w * RANGE) for x in xs)
        assert r["true_limit"] == pytest.approx(h, abs=1e-5)


def test_equal_to_the_target_is_feasible_and_a_small_miss_is_not(tmp_path):
    (tmp_path / "s.toml").write_text(study_text())
    p = POINTS[0]
    at_low = dip(p["friction"], p["mass"], A_LO)
    with campaign(tmp_path / "s.toml", tmp_path / "out") as (plan, camp):
        # target exactly the response at the feasible end: feasible there, the response rises after
        (eq,) = true_limits(plan, camp, [p], target=at_low)
        (miss,) = true_limits(plan, camp, [p], target=at_low - 0.5)
        # another target along the same line: its own first crossing
        (other,) = true_limits(plan, camp, [p], target=125.0)
    assert eq["true_status"] == "inside" and eq["true_limit"] == A_LO
    assert miss["true_status"] == "none_feasible" and math.isnan(miss["true_limit"])
    assert other["true_limit"] == pytest.approx(crossing(p["friction"], p["mass"], 125.0), abs=1e-5)


def test_xtol_is_a_fraction_of_the_range(tmp_path):
    (tmp_path / "s.toml").write_text(study_text())
    p = POINTS[0]
    f, m = p["friction"], p["mass"]
    g = lambda a: dip(f, m, a) - 120.0  # noqa: E731
    bad = min(i for i, s in enumerate(SCAN) if g(s) > 0)
    with campaign(tmp_path / "s.toml", tmp_path / "out") as (plan, camp):
        (r,) = true_limits(plan, camp, [p], xtol=0.02)
    # brentq itself, on the closed form, in the scan's bracket, at 0.02 of the 2.5 m/s^2 range
    want = brentq(g, SCAN[bad - 1], SCAN[bad], xtol=0.02 * RANGE, rtol=1e-12)
    assert r["true_limit"] == pytest.approx(want, abs=1e-12)
    assert abs(want - crossing(f, m)) > 1e-6  # the loose tolerance shows


def test_limit_runs_are_stored_as_limit_runs_without_per_run_progress(tmp_path):
    (tmp_path / "s.toml").write_text(study_text())
    events, done = [], []
    with campaign(tmp_path / "s.toml", tmp_path / "out") as (plan, camp):
        camp.progress = events.append
        calls = recorded(camp)
        true_limits(plan, camp, POINTS, on_round=done.append)
    assert events == []
    assert calls and all(kind == "limit" and quiet is True for _, kind, quiet, _ in calls)
    assert {run.kind for *_, runs in calls for run in runs.values()} == {"limit"}
    # points finished after each round: never more than there are, never fewer than before, all at the end
    assert done == sorted(done) and set(done) <= set(range(len(POINTS) + 1)) and done[-1] == len(POINTS)


def test_limit_checks_report_hand_out_and_reuse_truths(tmp_path):
    grid = [[5.0, 25.0], [10.0, 30.0], [15.0, 35.0]]
    (tmp_path / "s.toml").write_text(study_text(analysis_extra=f"limit_checks = {grid}"))
    rs = _plane_surrogate()
    events, truths = [], {}
    with campaign(tmp_path / "s.toml", tmp_path / "a") as (plan, camp):
        camp.progress = events.append
        calls = recorded(camp)
        rows = limit_checks(plan, camp, rs, truths_out=truths)
    checks = [dict(p) for p in plan.study.analysis.limit_checks]
    assert len(rows) == len(checks) == 3
    assert (events[0].phase, events[0].done, events[0].total, events[0].elapsed) == ("limit", 0, 3, 0.0)
    assert all(e.phase == "limit" and e.total == 3 and 0 <= e.done <= 3 and e.elapsed >= 0 for e in events)
    assert events[-1].done == 3
    for p, row in zip(checks, rows):
        f, m = p["friction"], p["mass"]
        truth = truths[point_key(p)]
        assert row["true_limit"] == truth["true_limit"] == pytest.approx(crossing(f, m), abs=1e-5)
        assert row["surrogate_limit"] == pytest.approx(_plane_limit(f, m), rel=1e-6)
        # warm-started at the surrogate's limit: its bracket is simulated
        h = row["surrogate_limit"]
        xs = simulated(calls, p)
        assert any(x == pytest.approx(h - 0.02 * RANGE) for x in xs)
        assert row["evaluations"] == truth["evaluations"] == len(set(truth["keys"])) == len(xs)
    with campaign(tmp_path / "s.toml", tmp_path / "b") as (plan, camp):
        calls = recorded(camp)
        again = limit_checks(plan, camp, rs, known=truths)
    assert calls == []  # every truth was known: nothing simulated in the new folder
    assert again == rows


def test_surrogate_limits_is_rs_limit_at_each_point():
    rs = _plane_surrogate()
    pts = [{"friction": 6.0, "mass": 26.0}, {"friction": 12.0, "mass": 33.0}]
    up = SimpleNamespace(solve="acceleration", target=120.0, side="upper")
    v, s = surrogate_limits(rs, up, pts)
    assert v == pytest.approx([_plane_limit(p["friction"], p["mass"]) for p in pts], rel=1e-6)
    assert list(s) == ["inside", "inside"] and s.dtype == object
    (v1,), (s1,) = surrogate_limits(rs, up, pts[:1])
    assert v1 == pytest.approx(_plane_limit(pts[0]["friction"], pts[0]["mass"]), rel=1e-6)
    for side, conf in (("upper", 0.95), ("lower", None), ("lower", 0.9)):
        an = SimpleNamespace(solve="acceleration", target=120.0, side=side)
        got, st = surrogate_limits(rs, an, pts, confidence=conf)
        for p, g, gs in zip(pts, got, st):
            kw = {} if conf is None else {"confidence": conf}
            one = rs.limit("acceleration", target=120.0, side=side, at=p, **kw)
            assert g == pytest.approx(float(one.value), nan_ok=True) and gs == one.status
    conservative, _ = surrogate_limits(rs, up, pts, confidence=0.95)
    assert np.all(conservative < v)  # the bound is reached earlier than the prediction
    ev, es = surrogate_limits(rs, up, [])
    assert ev.shape == (0,) and es.shape == (0,) and es.dtype == object and ev.dtype == float


def test_surrogate_limits_spreads_one_answer_over_every_point():
    # a surrogate answering once for all points (a limit that does not depend on them)
    rs = SimpleNamespace(limit=lambda *a, **k: SimpleNamespace(value=np.float64(1.5), status="inside"))
    an = SimpleNamespace(solve="acceleration", target=120.0, side="upper")
    v, s = surrogate_limits(rs, an, POINTS)
    assert list(v) == [1.5, 1.5, 1.5] and list(s) == ["inside"] * 3 and s.dtype == object
    v, s = surrogate_limits(rs, an, POINTS[:2])
    assert list(v) == [1.5, 1.5] and list(s) == ["inside"] * 2
    rs2 = SimpleNamespace(limit=lambda *a, **k: SimpleNamespace(value=np.array([1.0, 2.0, np.nan]),
                                                                   status=np.array(["inside", "all_feasible",
                                                                                    "none_feasible"])))
    v, s = surrogate_limits(rs2, an, POINTS)
    assert list(s) == ["inside", "all_feasible", "none_feasible"] and v[:2].tolist() == [1.0, 2.0]


def test_grid_verification_from_the_checks_alone():
    solve = SimpleNamespace(low=A_LO, high=A_HI)
    plan = SimpleNamespace(study=SimpleNamespace(analysis=SimpleNamespace(side="upper", solve="acceleration"),
                                                 factor=lambda name: {"acceleration": solve}[name]))
    truth = [1.0, 2.0, math.nan, 1.25, 1.25]
    nominal = [1.01, 1.9, 1.0, 1.25, 1.2]
    checks = [{"true_limit": t, "surrogate_limit": s} for t, s in zip(truth, nominal)]
    v = grid_verification(plan, checks, tolerance=0.02)
    # root tolerance: XTOL of the range, relative to the smallest finite simulator limit (1.0)
    assert v["resolution"] == pytest.approx(XTOL * RANGE / 1.0)
    assert v["n_grid"] == 5 and v["tolerance"] == 0.02 and v["n_fresh"] == 0
    assert v["max_rel_error"] == pytest.approx(0.05)  # |1.9 - 2| / 2, the NaN truth left out
    assert v["against"].endswith("at the 5 points of [analysis] limit_checks")  # the study's key
    assert v["unsafe_nominal"] == 1  # 1.01 above 1.0: optimistic for side = "upper"
    plan.study.analysis.side = "lower"
    # 1.9 below 2.0 and 1.2 below 1.25: optimistic for side = "lower"
    assert grid_verification(plan, checks, tolerance=0.02)["unsafe_nominal"] == 2
    plan.study.analysis.side = "upper"
    # a zero simulator limit (the range's end at 0) cannot scale the tolerance: the next smallest does
    zero = SimpleNamespace(low=0.0, high=2.5)
    plan.study.factor = lambda name: {"acceleration": zero}[name]
    v = grid_verification(plan, [{"true_limit": 0.0, "surrogate_limit": 0.0},
                                 {"true_limit": 0.5, "surrogate_limit": 0.5}])
    assert v["resolution"] == pytest.approx(XTOL * 2.5 / 0.5) and v["tolerance"] == 0.01
    v = grid_verification(plan, [{"true_limit": math.nan, "surrogate_limit": 1.0}])
    assert v["resolution"] == 0.0


def test_a_failure_met_by_the_root_finding_names_its_reason(tmp_path):
    # a simulator that fails strictly between the scan's bracket ends (the scan values
    # themselves succeed): only the root-finding meets the failure. The failed runs keep
    # finite responses: a failed run is never read as a value, whatever it carries
    import dataclasses

    (tmp_path / "s.toml").write_text(study_text())
    p = POINTS[0]
    with campaign(tmp_path / "s.toml", tmp_path / "out") as (plan, camp):
        ensure = camp.ensure

        def failing(pts, kind, **kw):
            runs = ensure(pts, kind, **kw)
            return {k: (dataclasses.replace(r, status="failed", reason="stalled")
                        if r.params["acceleration"] not in SCAN else r) for k, r in runs.items()}

        camp.ensure = failing
        (r,) = true_limits(plan, camp, [p])
    assert r["true_status"] == "simulation failed: stalled" and math.isnan(r["true_limit"])
    assert r["evaluations"] == 9 + 1  # the whole scan succeeded; brentq's first step inside failed


def test_the_scan_simulates_the_range_ends_exactly(tmp_path):
    # 0.3 + (0.9 - 0.3) is 0.9000000000000001: the scan's ends are the factor's own low and
    # high (the values a design run at the range's end has, so its store key is shared)
    (tmp_path / "s.toml").write_text(study_text().replace("low = 0.5\nhigh = 3.0", "low = 0.3\nhigh = 0.9"))
    p = POINTS[0]
    with campaign(tmp_path / "s.toml", tmp_path / "out") as (plan, camp):
        calls = recorded(camp)
        (r,) = true_limits(plan, camp, [p])
    xs = simulated(calls, p)
    assert r["true_status"] == "all_feasible" and r["true_limit"] == 0.9
    assert xs[0] == 0.3 and xs[-1] == 0.9 and len(xs) == 9


def test_true_limit_is_true_limits_at_one_point(tmp_path):
    (tmp_path / "s.toml").write_text(study_text())
    p = POINTS[1]
    want = crossing(p["friction"], p["mass"])
    with campaign(tmp_path / "s.toml", tmp_path / "out") as (plan, camp):
        plain = true_limit(plan, camp, p)
        calls = recorded(camp)
        hinted = true_limit(plan, camp, p, hint=want)
    assert set(plain) == set(hinted) == {"true_limit", "true_status", "evaluations"}
    assert plain["true_limit"] == pytest.approx(want, abs=1e-5) and plain["true_status"] == "inside"
    assert hinted["true_limit"] == pytest.approx(want, abs=1e-5)
    assert max(simulated(calls, p)) == pytest.approx(want + 0.02 * RANGE)  # the hint was used
