"""The steps of ``doe.refine`` one by one, without a simulator or a study folder.

Every expectation comes from the rules the module states (its docstring and the
constants' comments): the candidate grid, the neighbourhoods, when the simulator
checks, the stopping rule, the scores, the greedy spread batch, the budget, the
hyperparameter schedule and the root tolerance. A whole refinement runs here on a
fake surrogate whose limit error is set by hand, and a fake simulator that gives
each run at once, so a test takes milliseconds (the studies of
``test_refine.py`` take seconds each).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

import doe.refine as refine_mod
from doe.folder.store import run_key
from doe.grids import grid_points
from doe.limits import point_key
from doe.refine import (CHECK_SCAN, CHECK_XTOL, REOPTIMISE_GROWTH, STOP_FRACTION, UNCERTAINTY_FRACTION,
                        _check, _check_due, _checked_errors, _choose_batch, _contour_value, _Grids, _grids,
                        _judge_rounds, _kind_of, _limits_table, answers_agree, _round_row, _scores, _training_rows,
                        _uncertainty, candidate_points, refine, relative_errors, root_tolerance)
from doe.study.schema import Analysis, Factor, Refine

A = Factor("a", "", 1.0, 3.0, "pa")
B = Factor("b", "", 0.0, 4.0, "pb")
S = Factor("s", "", 2.0, 10.0, "ps")  # the solve factor


def _key(p, names):
    return tuple(round(p[n], 9) for n in names)


# ------------------------------------------------------------------ the grids
def test_candidates_are_the_finer_grid_without_the_check_points():
    check = list(grid_points([A, B], (3, 2)))
    cands = candidate_points([A, B], (3, 2), check)
    # 4 n - 3 levels: 9 of a and 5 of b; the 3 x 2 check grid lies on it
    fine = {(a, b) for a in np.linspace(1.0, 3.0, 9) for b in np.linspace(0.0, 4.0, 5)}
    got = {(p["a"], p["b"]) for p in cands}
    assert len(cands) == 9 * 5 - 3 * 2 == len(got)
    assert got == fine - {(p["a"], p["b"]) for p in check}


def test_a_check_point_off_the_finer_grid_removes_no_candidate_and_rounding_noise_does():
    check = list(grid_points([A], (3,)))
    base = candidate_points([A], (3,), check)
    assert len(base) == 6
    # an extra check point between the finer levels takes nothing away
    assert candidate_points([A], (3,), check + [{"a": 1.1}]) == base
    # one on a finer level, off by far less than 1e-12, takes that level
    fewer = candidate_points([A], (3,), check + [{"a": 1.25 + 1e-14}])
    assert [p["a"] for p in fewer] == [p["a"] for p in base if p["a"] != 1.25]


def test_a_check_level_with_more_digits_than_the_rounding_still_removes_its_candidate():
    third = Factor("f", "", 0.0, 2.0 / 3.0, "pf")  # the middle check level is 1/3
    check = list(grid_points([third], (3,)))
    cands = candidate_points([third], (3,), check)
    assert len(cands) == 6 and all(abs(p["f"] - 1.0 / 3.0) > 1e-3 for p in cands)


def test_neighbourhoods_are_one_check_spacing_in_coded_units():
    rf = Refine(grid=grid_points([A], (3,)), grid_levels=(3,))
    extra = {"a": 1.8}
    g = _grids([A], rf, [extra])
    assert g.check == [*rf.grid, extra]
    assert g.step == pytest.approx(1.0)  # three levels on [-1, 1]
    coded_c = np.array([(p["a"] - 2.0) / 1.0 for p in g.check])
    coded_a = np.array([(p["a"] - 2.0) / 1.0 for p in g.cands])
    assert g.Xa[:, 0] == pytest.approx(coded_a)
    assert sorted(coded_a) == pytest.approx([-0.75, -0.5, -0.25, 0.25, 0.5, 0.75])
    want = np.abs(coded_a[:, None] - coded_c[None, :]) <= 1.0 * 1.01
    assert g.near.shape == (6, 4) and (g.near == want).all()
    # a candidate a quarter-step away is next to its check point, and not to the far end
    i = int(np.argmin(np.abs(coded_a + 0.75)))
    assert list(g.near[i]) == [True, True, False, True]


def test_the_spacing_is_that_of_the_finest_level_count():
    rf = Refine(grid=grid_points([A, B], (3, 5)), grid_levels=(3, 5))
    g = _grids([A, B], rf, [])
    assert g.step == pytest.approx(0.5)  # five levels on [-1, 1]
    d = np.linalg.norm(g.Xa[:, None, :] - np.array(
        [[(p["a"] - 2.0), (p["b"] - 2.0) / 2.0] for p in g.check])[None, :, :], axis=2)
    assert (g.near == (d <= 0.5 * 1.01)).all()


def test_an_explicit_list_of_check_points_has_no_candidates():
    rf = Refine(grid=({"a": 1.5}, {"a": 2.5}), grid_levels=None)
    g = _grids([A], rf, [])
    assert g.cands == [] and g.Xa.shape == (0, 1) and g.near.shape == (0, 2)
    assert g.step == pytest.approx(2.0)


# ------------------------------------------------------------ errors and stops
def test_relative_error_uses_the_truths_magnitude():
    err = relative_errors(np.array([-1.1, 1.0]), np.array([-1.0, 0.0]))
    assert err[0] == pytest.approx(0.1, rel=1e-12)
    assert err[1] > 1e299  # any miss of a zero limit is as good as infinitely far
    # no limit on either side agrees; a limit against none is infinitely wrong, either way round
    err = relative_errors(np.array([np.nan, np.nan, 2.0, 2.0]), np.array([np.nan, 1.0, np.nan, 2.0]))
    assert err[0] == 0.0 and np.isinf(err[1]) and np.isinf(err[2]) and err[3] == 0.0
    # a table's column of objects (None for no limit) is read as numbers
    err = relative_errors(pd.Series([1.1, None], dtype=object), pd.Series([1.0, None], dtype=object))
    assert err[0] == pytest.approx(0.1) and err[1] == 0.0


def _g(check=(1, 2), cands=(1,)):
    check, cands = [{"a": float(x)} for x in check], [{"a": float(x)} for x in cands]
    return _Grids(check, cands, np.zeros((len(cands), 1)), 1.0, np.ones((len(cands), len(check)), bool))


def test_the_check_is_due_when_the_surrogate_is_sure_or_no_round_is_left():
    tol = 0.5  # the bound is 0.25, exactly representable
    g, v = _g(), np.array([1.0, 2.0])
    assert UNCERTAINTY_FRACTION == 0.5
    assert _check_due(v, [], g, tol, 0.25, False)  # at the bound
    assert not _check_due(v, [], g, tol, 0.26, False)
    assert _check_due(v, [], g, tol, 0.26, True)  # the next batch would pass the budget
    assert _check_due(v, [], _g(cands=()), tol, 0.26, False)  # nowhere left to add runs


def test_settled_limits_make_the_check_due():
    tol, g = 0.5, _g()
    prev = [(np.array([1.0, 2.0]), None)]
    assert _check_due(np.array([1.25, 2.0]), prev, g, tol, 9.0, False)  # moved by 25 %: the bound
    assert not _check_due(np.array([1.26, 2.0]), prev, g, tol, 9.0, False)
    assert not _check_due(np.array([1.0, 2.6]), prev, g, tol, 9.0, False)  # the largest move counts
    # one check point is enough to settle
    one = _g(check=(1,))
    assert _check_due(np.array([1.25]), [(np.array([1.0]), None)], one, tol, 9.0, False)
    # no check points: nothing can have settled (and nothing is compared)
    assert not _check_due(np.zeros(0), [(np.zeros(0), None)], _g(check=()), tol, 9.0, False)


def test_a_round_row_starts_with_its_errors_unknown():
    row = _round_row(3, 8, 2, 40, 16, 30, "kept", 0.07, None)
    assert row == {"round": 3, "runs": 8, "check_runs": 2, "simulations": 40, "refine_runs": 16,
                   "training_runs": 30, "hyperparameters": "kept", "max_rel_uncertainty": 0.07,
                   "checked": False, "max_rel_error": row["max_rel_error"],
                   "median_rel_error": row["median_rel_error"], "points_above_tolerance": -1,
                   "status_mismatches": -1, "stop": ""}
    assert math.isnan(row["max_rel_error"]) and math.isnan(row["median_rel_error"])
    assert _round_row(0, 0, 0, 0, 0, 0, "optimised", 0.0, np.array([1.0]))["checked"] is True


def test_refinement_stops_at_half_the_tolerance_with_every_status_of_the_simulators_kind():
    assert STOP_FRACTION == 0.5
    tol = 0.25  # stop at 12.5 %, exactly representable
    L, Ls = np.array([1.0, 2.0, np.nan, 4.0]), ["inside", "inside", "none_feasible", "high_feasible"]
    v = np.array([1.0, 2.25, np.nan, 4.0])
    row = {}
    err, stop = _checked_errors(row, v, ["inside", "inside", "none_feasible", "all_feasible"], L, Ls, tol)
    assert err == pytest.approx([0.0, 0.125, 0.0, 0.0])
    assert row["max_rel_error"] == 0.125 and row["median_rel_error"] == 0.0
    assert stop  # 12.5 % is at the bound, and all_feasible is the same answer as high_feasible
    row = {}
    assert not _checked_errors(row, np.array([1.25, 2.26, np.nan, 4.5]),
                               ["inside", "inside", "none_feasible", "all_feasible"], L, Ls, tol)[1]
    assert row["median_rel_error"] == pytest.approx(0.125 + 0.005 / 2)  # of 0.25, 0.13, 0, 0.125
    # one status of another kind is enough to go on, even with no error
    assert not _checked_errors({}, v, ["inside", "inside", "inside", "all_feasible"], L, Ls, tol)[1]
    row = {}
    assert _checked_errors(row, np.zeros(0), [], np.zeros(0), [], tol)[1]
    assert row == {"max_rel_error": 0.0, "median_rel_error": 0.0}


def test_every_round_is_judged_against_the_simulators_limits():
    L, Ls, tol = np.array([1.0, 2.0, 4.0]), ["inside", "inside", "low_feasible"], 0.125
    rows = [{"checked": False}, {"checked": True, "max_rel_error": 0.5, "median_rel_error": 0.5}]
    preds = [(np.array([1.25, 2.0, 4.125]), ["inside", "none_feasible", "all_feasible"]),
             (np.array([1.125, 2.0, 4.0]), ["inside", "inside", "inside"])]
    _judge_rounds(rows, preds, L, Ls, tol)
    assert rows[0]["max_rel_error"] == 0.25
    assert rows[0]["median_rel_error"] == 0.03125
    assert rows[0]["points_above_tolerance"] == 1  # 25 %; 3.125 % is within 12.5 %
    assert rows[0]["status_mismatches"] == 1  # none against inside; all_feasible is low_feasible's kind
    # a checked round keeps the errors written when it was checked
    assert rows[1]["max_rel_error"] == 0.5 and rows[1]["median_rel_error"] == 0.5
    assert rows[1]["points_above_tolerance"] == 0  # 12.5 % is not above 12.5 %
    # a limit of 4.0 against the whole range whose end is 4.0: one answer read at the range's end
    assert rows[1]["status_mismatches"] == 0
    far = [{"checked": True, "max_rel_error": 0.5, "median_rel_error": 0.5}]
    _judge_rounds(far, [(np.array([1.125, 2.0, 3.0]), ["inside", "inside", "inside"])], L, Ls, tol)
    assert far[0]["points_above_tolerance"] == 1 and far[0]["status_mismatches"] == 1  # 25 % short of the end
    # every status of the simulator's kind: no mismatch
    alike = [{"checked": True, "max_rel_error": 0.0, "median_rel_error": 0.0}]
    _judge_rounds(alike, [(np.array([1.0, 2.0]), ["all_feasible", "all_feasible"])], np.array([1.0, 2.0]),
                  ["low_feasible", "high_feasible"], tol)
    assert alike[0]["status_mismatches"] == 0
    empty = [{"checked": False}]
    _judge_rounds(empty, [(np.zeros(0), [])], np.zeros(0), [], tol)
    assert empty[0]["max_rel_error"] == 0.0 and empty[0]["median_rel_error"] == 0.0


@pytest.mark.parametrize("status, kind", [
    ("all_feasible", "all"), ("high_feasible", "all"), ("low_feasible", "all"),
    ("none_feasible", "none"), ("simulation failed: NaN", "none"), ("inside", "inside"),
    ("boundary", "inside")])
def test_a_status_reduces_to_what_the_simulator_can_confirm(status, kind):
    assert _kind_of(status) == kind
    assert _kind_of(np.array([status], dtype=object)[0]) == kind


@pytest.mark.parametrize("status, value, truth_status, truth, agree", [
    # the whole range (its end, 2.0) against a limit 0.12 % inside it: one answer read at the end
    ("all_feasible", 2.0, "inside", 1.9977, True),
    ("inside", 1.9977, "all_feasible", 2.0, True),
    # side = "lower": the whole range's answer is the low end
    ("low_feasible", 0.5, "inside", 0.503, True),
    # the whole range 5 % beyond the simulator's limit is a wrong answer, not a near one
    ("all_feasible", 2.0, "inside", 1.9, False),
    # a limit against none is never the same answer, however close the numbers
    ("inside", 1.0, "none_feasible", np.nan, False),
    ("none_feasible", np.nan, "inside", 1.0, False),
    ("simulation failed: NaN", np.nan, "none_feasible", np.nan, True),
    # two limits are the same kind of answer; how far apart they are is the error's business
    ("inside", 1.5, "inside", 1.0, True)])
def test_a_limit_at_the_ranges_end_and_the_whole_range_are_one_answer(status, value, truth_status, truth, agree):
    got = answers_agree(np.array([status], dtype=object), np.array([value]), [truth_status],
                        np.array([truth]), 0.01)
    assert got.tolist() == [agree]


# ------------------------------------------------------------- choosing runs
def test_scores_add_the_worst_excess_error_next_to_a_candidate():
    tol = 0.1  # the bound is 5 %
    near = np.array([[True, True, False], [False, True, True], [False, False, False]])
    g = _Grids([{}] * 3, [{}] * 3, np.zeros((3, 1)), 1.0, near)
    unc = np.array([0.01, 0.02, 0.03])
    assert _scores(g, unc, None, tol) == pytest.approx(unc)  # before the check
    err = np.array([0.07, 0.04, np.inf])
    # excess: 2 %, none, and 1 for a check point the surrogate misses altogether
    assert _scores(g, unc, err, tol) == pytest.approx([0.01 + 0.02, 0.02 + 1.0, 0.03])
    nan_err = np.array([np.nan, 0.0, 0.0])
    assert _scores(g, unc, nan_err, tol) == pytest.approx([0.01 + 1.0, 0.02, 0.03])
    empty = _Grids([{}], [], np.zeros((0, 1)), 1.0, np.zeros((0, 1), bool))
    assert _scores(empty, np.zeros(0), np.array([0.5]), tol).shape == (0,)
    nothing = _Grids([], [], np.zeros((0, 1)), 1.0, np.zeros((0, 0), bool))
    assert _scores(nothing, np.zeros(0), np.zeros(0), tol).shape == (0,)


def _line_grid():
    rf = Refine(grid=grid_points([A], (3,)), grid_levels=(3,))
    return _grids([A], rf, [])


def _plan():
    return SimpleNamespace(fingerprint="fp")


def test_the_best_candidate_is_simulated_on_its_predicted_contour():
    g = _line_grid()  # candidates at coded -0.75, -0.5, -0.25, 0.25, 0.5, 0.75 (a = 1.25 .. 2.75)
    a = np.array([p["a"] for p in g.cands])
    score = np.array([0.1, 0.2, 0.9, 0.3, 0.0, 0.0])
    va = 3.0 + a
    sa = np.array(["inside"] * 6, dtype=object)
    pts, keys = _choose_batch(_plan(), g, [A], S, "upper", va, sa, score, set(), 1)
    assert pts == [{"pa": a[2], "ps": 3.0 + a[2]}]
    assert keys == [run_key("fp", pts[0])]


@pytest.mark.parametrize("side, end, other", [("upper", 2.0, 10.0), ("lower", 10.0, 2.0)])
def test_a_candidate_without_a_limit_is_simulated_at_its_sides_feasible_end(side, end, other):
    g = _line_grid()
    score = np.array([0.9, 0.8, 0.0, 0.0, 0.0, 0.0])
    va = np.array([np.nan, 5.0, 5.0, 5.0, 5.0, 5.0])
    sa = np.array(["none_feasible", "all_feasible"] + ["inside"] * 4, dtype=object)
    pts, _ = _choose_batch(_plan(), g, [A], S, side, va, sa, score, set(), 2)
    # no limit: the feasible end; feasible everywhere: the other end, where it would fail first
    assert [p["ps"] for p in pts] == [end, other]


def test_equal_scores_are_taken_in_the_candidates_order():
    n = 40
    cands = [{"a": 1.0 + 2.0 * i / (n - 1)} for i in range(n)]
    Xa = np.array([[-1.0 + 2.0 * i / (n - 1)] for i in range(n)])
    g = _Grids([{"a": 1.0}], cands, Xa, 0.01, np.ones((n, 1), bool))
    score = np.array([0.5] * 20 + [1.0] * 20)
    va, sa = np.full(n, 5.0), np.array(["inside"] * n, dtype=object)
    pts, _ = _choose_batch(_plan(), g, [A], S, "upper", va, sa, score, set(), 6)
    # a spacing far below the candidates' distances: no discount, the order of the grid breaks ties
    assert [p["pa"] for p in pts] == [c["a"] for c in cands[20:26]]


def test_a_discount_reaches_one_at_twice_the_spacing_and_stops_there():
    # spacing 0.5 coded: a candidate 1.0 from the pick is not discounted, nor is one 1.5 away more
    cands = [{"a": 1.0}, {"a": 2.0}, {"a": 2.5}]
    g = _Grids([{"a": 1.0}], cands, np.array([[-1.0], [0.0], [0.5]]), 0.5, np.ones((3, 1), bool))
    va, sa = np.full(3, 5.0), np.array(["inside"] * 3, dtype=object)
    pts, _ = _choose_batch(_plan(), g, [A], S, "upper", va, sa, np.array([1.0, 0.5, 0.4]), set(), 2)
    assert [p["pa"] for p in pts] == [1.0, 2.0]


def test_discounts_add_up_over_the_picks_of_a_batch():
    g = _line_grid()  # coded -0.75, -0.5, -0.25, 0.25, 0.5, 0.75; spacing 1
    score = np.array([1.0, 0.95, 0.0, 0.8, 0.0, 0.9])
    va, sa = np.full(6, 5.0), np.array(["inside"] * 6, dtype=object)
    pts, _ = _choose_batch(_plan(), g, [A], S, "upper", va, sa, score, set(), 3)
    # after -0.75 and 0.75: -0.5 keeps 1/8 of the first discount times 5/8 of the second (0.074),
    # 0.25 keeps 1/2 times 1/4 (0.1)
    assert [p["pa"] for p in pts] == [1.25, 2.75, 2.25]


def test_a_batch_spreads_each_pick_discounting_its_neighbours():
    g = _line_grid()
    score = np.array([1.0, 0.9, 0.0, 0.0, 0.0, 0.5])
    va = np.full(6, 5.0)
    sa = np.array(["inside"] * 6, dtype=object)
    pts, _ = _choose_batch(_plan(), g, [A], S, "upper", va, sa, score, set(), 2)
    # the second best is a quarter-step from the first: it gives way to the far candidate
    assert [p["pa"] for p in pts] == [1.25, 2.75]
    # with a distant runner-up nothing is discounted
    score = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.9])
    pts, _ = _choose_batch(_plan(), g, [A], S, "upper", va, sa, score, set(), 2)
    assert [p["pa"] for p in pts] == [1.25, 2.75]


def test_a_pick_just_inside_twice_the_spacing_is_discounted_and_one_beyond_is_not():
    # weights fall linearly to 0 at the pick and reach 1 at twice the check spacing
    check = [{"a": 1.0}, {"a": 3.0}]
    cands = [{"a": 1.0}, {"a": 2.9}, {"a": 3.0}]
    Xa = np.array([[-1.0], [0.9], [1.0]])
    g = _Grids(check, cands, Xa, 1.0, np.ones((3, 2), bool))
    va, sa = np.full(3, 5.0), np.array(["inside"] * 3, dtype=object)
    # 2.9 is 1.9 spacings from the pick (weight 0.95), 3.0 two (weight 1)
    pts, _ = _choose_batch(_plan(), g, [A], S, "upper", va, sa, np.array([1.0, 0.99, 0.96]), set(), 2)
    assert [p["pa"] for p in pts] == [1.0, 3.0]
    pts, _ = _choose_batch(_plan(), g, [A], S, "upper", va, sa, np.array([1.0, 0.99, 0.94]), set(), 2)
    assert [p["pa"] for p in pts] == [1.0, 2.9]


def test_runs_already_simulated_or_picked_are_passed_over():
    g = _line_grid()
    score = np.array([0.0, 0.0, 0.9, 0.0, 0.0, 0.0])
    va = np.full(6, 5.0)
    sa = np.array(["inside"] * 6, dtype=object)
    first = {"pa": 1.75, "ps": 5.0}
    pts, _ = _choose_batch(_plan(), g, [A], S, "upper", va, sa, score, {run_key("fp", first)}, 1)
    assert pts == [{"pa": 1.25, "ps": 5.0}]  # equal scores: the first in the grid's order
    # more runs asked for than candidates: every candidate once, then no more
    pts, keys = _choose_batch(_plan(), g, [A], S, "upper", va, sa, score, set(), 10)
    assert len(pts) == 6 == len(set(keys)) and pts[0] == first
    # two candidates on one run (the same point): the second is passed over
    same = _Grids(g.check, [{"a": 1.5}, {"a": 1.5}], np.array([[-0.5], [-0.5]]), 1.0,
                  np.ones((2, 3), bool))
    pts, _ = _choose_batch(_plan(), same, [A], S, "upper", va[:2], sa[:2], np.array([1.0, 1.0]), set(), 2)
    assert pts == [{"pa": 1.5, "ps": 5.0}]


@pytest.mark.parametrize("side, feasible, other", [("upper", 2.0, 10.0), ("lower", 10.0, 2.0)])
def test_a_candidate_without_a_limit_is_simulated_at_a_range_end(side, feasible, other):
    assert _contour_value(None, "none_feasible", S, side) == feasible
    assert _contour_value(math.nan, "none_feasible", S, side) == feasible
    assert _contour_value(np.float64(math.inf), "inside", S, side) == feasible
    assert _contour_value(7.0, "all_feasible", S, side) == other
    assert _contour_value(7.5, "inside", S, side) == 7.5
    assert _contour_value(11.0, "inside", S, side) == 10.0  # clipped into the range
    assert _contour_value(1.0, "inside", S, side) == 2.0


def test_only_finished_runs_train_the_surrogate():
    points = [{"pa": 1.0, "ps": 3.0}, {"pa": 2.0, "ps": 4.0}, {"pa": 3.0, "ps": 5.0}]
    keys = ["k1", "k2", "k3"]
    stored = {"k1": SimpleNamespace(status="done", responses={"y": 1.5, "c": 0.5}),
              "k2": SimpleNamespace(status="failed", responses={}),
              "k3": SimpleNamespace(status="done", responses={"y": 2.5})}
    rows = _training_rows([A, S], ["y", "c"], points, keys, stored)
    assert rows[0] == {"a": 1.0, "s": 3.0, "y": 1.5, "c": 0.5}
    assert rows[1]["a"] == 3.0 and rows[1]["y"] == 2.5 and math.isnan(rows[1]["c"])
    assert len(rows) == 2


# ------------------------------------------------------- uncertainty, tolerance
def test_uncertainty_is_the_gap_relative_to_the_nominal_limit():
    got = _uncertainty(np.array([5.0, -4.0, np.nan, 0.0]), np.array([4.0, -5.0, 4.0, 0.0]), S, "upper")
    # a missing nominal limit stands at the feasible end: the low end for an upper limit
    assert got == pytest.approx([0.2, 0.25, (4.0 - 2.0) / 2.0, 0.0])
    got = _uncertainty(np.array([np.nan, 6.0]), np.array([4.0, np.nan]), S, "lower")
    assert got == pytest.approx([(10.0 - 4.0) / 10.0, (10.0 - 6.0) / 6.0])
    # a nominal limit of 0: the gap relative to 1e-12 of the range
    assert _uncertainty(np.array([0.0]), np.array([8e-12]), S, "upper") == pytest.approx([1.0])


@pytest.mark.parametrize("low, high, smallest", [(2.0, 10.0, 2.0), (-10.0, -2.0, 2.0), (-3.0, 5.0, 3.0),
                                                  (0.0, 8.0, 8e-3), (-8.0, 0.0, 8e-3)])
def test_the_simulators_resolution_is_a_twentieth_of_the_tolerance_at_the_smallest_limit(low, high, smallest):
    assert CHECK_XTOL == 0.05
    solve = Factor("s", "", low, high, "ps")
    tol = 0.02
    assert root_tolerance(Refine(tolerance=tol), solve) == pytest.approx(tol / 20.0 * smallest, rel=1e-12)


def test_the_check_reuses_known_limits_and_brackets_the_others_at_half_the_tolerance(monkeypatch):
    calls = []

    def fake_true_limits(plan, sim, points, hints, hint_width, scan, xtol):
        calls.append(dict(points=points, hints=hints, widths=hint_width, scan=scan, xtol=xtol))
        return [{"true_limit": 10.0 * p["a"], "point": p} for p in points]

    monkeypatch.setattr(refine_mod, "true_limits", fake_true_limits)
    check = [{"a": 1.0}, {"a": 2.0}, {"a": 3.0}, {"a": 1.5}]
    known = {point_key({"a": 2.0}): {"true_limit": -1.0}}
    rf = Refine(tolerance=0.02)
    out = _check(None, None, None, rf, S, check, [4.0, 5.0, 6.0, math.nan], known)
    assert [r["true_limit"] for r in out] == [10.0, -1.0, 30.0, 15.0]
    (c,) = calls
    assert c["points"] == [{"a": 1.0}, {"a": 3.0}, {"a": 1.5}]
    assert c["hints"] == [4.0, 6.0] + [c["hints"][2]] and math.isnan(c["hints"][2])
    # half-width tolerance / 2 of the hint, at least 1e-3 of the range; none without a hint
    assert c["widths"] == pytest.approx([0.01 * 4.0 / 8.0, 0.01 * 6.0 / 8.0, 0.0])
    assert c["scan"] == CHECK_SCAN
    assert c["xtol"] == pytest.approx(root_tolerance(rf, S) / 8.0)
    out = _check(None, None, None, Refine(tolerance=1e-5), S, [{"a": 1.0}], [4.0], {})
    assert calls[-1]["widths"] == pytest.approx([1e-3])


# ------------------------------------------------------- whole refinement, fakes
def truth(a):
    return 2.0 + 2.0 * np.asarray(a, float)  # the simulator's limit of s at a


class FakeSurrogate:
    """Limits off the truth by ``miss`` (relative); the conservative one 5 % lower."""

    def __init__(self, miss, log, options):
        self.miss, self.log, self.options = miss, log, options

    def limit(self, solve, target, side, at, confidence=None):
        v = truth(at["a"]) * (1.0 + self.miss)
        if confidence is not None:
            v = v * 0.95
        return SimpleNamespace(value=v, status=np.array(["inside"] * len(v), dtype=object))

    def refit_options(self, optimize=True):
        return {"optimize": optimize}


class FakeSim:
    def __init__(self):
        self.batches, self.asked = [], []

    def ensure(self, points, purpose, label=""):
        self.batches.append(list(points))
        self.asked.append((purpose, label))
        return {run_key("fp", p): SimpleNamespace(status="done", responses={"y": 1.0}) for p in points}


def _setup(monkeypatch, miss_of_runs, budget=100, batch=5, levels=5, candidates=True):
    rf = Refine(tolerance=0.02, budget=budget, batch=batch, grid=grid_points([A], (levels,)),
                grid_levels=(levels,) if candidates else None, kind="gp")
    an = Analysis(target=1.0, solve="s", response="y", side="upper")
    study = SimpleNamespace(analysis=an, refine=rf, factor_names=["a", "s"], factors=[A, S],
                            factor={"a": A, "s": S}.__getitem__)
    plan = SimpleNamespace(study=study, fingerprint="fp")
    log = {"fits": [], "checks": []}

    def fit(table, **options):
        log["fits"].append((len(table), options))
        return FakeSurrogate(miss_of_runs(len(table)), log, options)

    sim = FakeSim()

    def fake_true_limits(plan_, sim_, points, hints, hint_width, scan, xtol):
        assert plan_ is plan and sim_ is sim  # the study's plan and simulator find the limits
        log["checks"].append((points, list(hints)))
        return [{"true_limit": float(truth(p["a"])), "true_status": "inside", "keys": {f"check {p['a']}"}}
                for p in points]

    monkeypatch.setattr(refine_mod, "true_limits", fake_true_limits)
    train = pd.DataFrame({"a": np.linspace(1.0, 3.0, 10), "s": np.full(10, 4.0), "y": np.ones(10)})
    return plan, sim, train, fit, log


def test_refinement_checks_once_settled_and_stops_at_the_tolerance(monkeypatch):
    # 10 % off until 20 runs, exact from then on; the conservative gap (5 %) never settles it
    plan, sim, train, fit, log = _setup(monkeypatch, lambda n: 0.1 if n < 20 else 0.0)
    seen = []
    res = refine(plan, sim, train, fit, {"design"}, progress=lambda r, e: seen.append((r, e)))
    rounds = res.rounds
    assert res.stop == "tolerance"
    assert list(rounds["round"]) == [0, 1, 2]
    assert list(rounds["runs"]) == [0, 5, 5] and list(rounds["refine_runs"]) == [0, 5, 10]
    assert list(rounds["training_runs"]) == [10, 15, 20]
    # round 1 repeats round 0's limits: settled, so the simulator checks then, warm-started there
    assert list(rounds["checked"]) == [False, True, True]
    assert list(rounds["check_runs"]) == [0, 5, 0]
    assert list(rounds["simulations"]) == [1, 1 + 5 + 5, 1 + 10 + 5]
    (points, hints), = log["checks"]
    assert hints == pytest.approx(list(1.1 * truth([p["a"] for p in points])))
    assert list(rounds["max_rel_error"]) == pytest.approx([0.1, 0.1, 0.0])
    assert list(rounds["points_above_tolerance"]) == [5, 5, 0]
    assert list(rounds["stop"]) == ["", "", "tolerance"]
    # growth 1.5 re-optimises (warm-started) before the check, and never after it
    assert REOPTIMISE_GROWTH == 1.5
    assert [o for _, o in log["fits"]] == [{}, {"optimize": True}, {"optimize": False}]
    assert list(rounds["hyperparameters"]) == ["optimised", "re-optimised", "kept"]
    assert seen[0][0] == 0 and math.isnan(seen[0][1]) and seen[1:] == [(1, pytest.approx(0.1)), (2, 0.0)]
    assert len(res.training) == 20 and res.surrogate.miss == 0.0
    assert list(res.training.columns) == ["a", "s", "y"] and list(res.training.index) == list(range(20))
    # the new runs train at the factors they were simulated at
    new = pd.DataFrame([{"a": p["pa"], "s": p["ps"]} for b in sim.batches for p in b])
    assert res.training[["a", "s"]].iloc[10:].to_numpy() == pytest.approx(new.to_numpy())
    # the store is asked for refinement runs, labelled with the round and what drives it
    assert sim.asked == [("refine", "refine round 1 (uncertainty 5 %)"), ("refine", "refine round 2 (error 10 %)")]
    assert res.keys >= {"design", "check 1.0", "check 2.0", "check 3.0"} and len(res.keys) == 16
    assert set(res.truths) == {point_key(p) for p in plan.study.refine.grid}
    # limits.csv: the last round's limits against the simulator's
    grid = np.linspace(1.0, 3.0, 5)
    assert list(res.limits["nominal_limit"]) == pytest.approx(list(truth(grid)))
    assert list(res.limits["conservative_limit"]) == pytest.approx(list(0.95 * truth(grid)))
    assert list(res.limits["confirmed"]) == [True] * 5 and list(res.limits["origin"]) == ["grid"] * 5
    # each batch is placed on the predicted contour of candidates, never at a check point
    for batch in sim.batches:
        assert len(batch) == 5
        assert not {p["pa"] for p in batch} & set(grid)


def test_the_budget_stops_a_surrogate_that_never_reaches_the_tolerance(monkeypatch):
    plan, sim, train, fit, log = _setup(monkeypatch, lambda n: 0.1, budget=12)
    res = refine(plan, sim, train, fit, set())
    # 0 + 5 and 5 + 5 fit in 12 runs; 10 + 5 would not: the check is due then, and the stop
    assert res.stop == "budget"
    assert list(res.rounds["refine_runs"]) == [0, 5, 10]
    assert list(res.rounds["stop"]) == ["", "", "budget"]
    assert res.rounds["checked"].iloc[-1]
    # a budget given to the call replaces [refine] budget
    res = refine(plan, sim, train, fit, set(), budget=5)
    assert list(res.rounds["refine_runs"]) == [0, 5] and res.stop == "budget"


def test_without_candidates_the_check_comes_at_once_and_refinement_ends(monkeypatch):
    plan, sim, train, fit, log = _setup(monkeypatch, lambda n: 0.1, candidates=False)
    res = refine(plan, sim, train, fit, set(), first_round=4)
    assert res.stop == "no candidates" and list(res.rounds["round"]) == [4]
    assert res.rounds["checked"].iloc[0] and res.rounds["check_runs"].iloc[0] == 5
    assert sim.batches == []


def test_candidates_all_simulated_already_end_refinement_with_the_check_made(monkeypatch):
    plan, sim, train, fit, log = _setup(monkeypatch, lambda n: 0.1)
    g = _grids([A], plan.study.refine, [])
    # every candidate's contour run is in the store already
    seen = {run_key("fp", {"pa": p["a"], "ps": float(1.1 * truth(p["a"]))}) for p in g.cands}
    res = refine(plan, sim, train, fit, seen)
    assert res.stop == "no candidates" and len(res.rounds) == 1 and list(res.rounds["stop"]) == ["no candidates"]
    row = res.rounds.iloc[0]
    # the check was not due (nothing settled yet), so it is made after the last round
    assert row["checked"] and row["check_runs"] == 5 and row["simulations"] == len(seen) + 5
    assert row["max_rel_error"] == pytest.approx(0.1)
    assert sim.batches == []


def test_the_limits_table_marks_extra_checks_and_confirms_only_the_same_kind():
    rs = FakeSurrogate(0.0, None, None)
    an = Analysis(target=1.0, solve="s", response="y", side="upper")
    rf = Refine(tolerance=0.02, grid=({"a": 1.0}, {"a": 2.0}), grid_levels=None)
    check = [{"a": 1.0}, {"a": 2.0}, {"a": 3.0}]
    last = (np.array([4.0, 6.0, 8.5]), np.array(["inside", "inside", "inside"], dtype=object))
    L, Ls = truth([1.0, 2.0, 3.0]), ["inside", "none_feasible", "inside"]
    t = _limits_table(rs, an, rf, S, check, last, L, Ls)
    assert list(t["origin"]) == ["grid", "grid", "verify"]
    # a point beside a jump of an earlier verification says so
    assert list(_limits_table(rs, an, rf, S, check, last, L, Ls, origins=["jump"])["origin"]) == \
        ["grid", "grid", "jump"]
    assert list(t["rel_error"]) == pytest.approx([0.0, 0.0, 0.0625])
    # within 2 % and of the simulator's kind; a wrong kind or a 6 % miss is not confirmed
    assert list(t["confirmed"]) == [True, False, False]
    assert list(t["status"]) == ["inside"] * 3 and list(t["conservative_status"]) == ["inside"] * 3
    # at the tolerance itself, and all_feasible for the simulator's high_feasible: confirmed
    rf4 = Refine(tolerance=0.25, grid=rf.grid, grid_levels=None)
    last = (np.array([5.0, 6.0, 8.0]), np.array(["inside", "all_feasible", "inside"], dtype=object))
    t4 = _limits_table(rs, an, rf4, S, check, last, L, ["inside", "high_feasible", "inside"])
    assert list(t4["rel_error"]) == [0.25, 0.0, 0.0] and list(t4["confirmed"]) == [True, True, True]
    assert list(t4["status"]) == ["inside", "all_feasible", "inside"]
    assert list(t["simulator_limit"]) == pytest.approx(list(L)) and list(t["simulator_status"]) == Ls
    assert list(t["conservative_limit"]) == pytest.approx(list(0.95 * L))
    assert (t["simulator_tolerance"] == root_tolerance(rf, S)).all()
    assert list(t["a"]) == [1.0, 2.0, 3.0]


def test_hyperparameters_stay_after_the_check_however_the_runs_grow(monkeypatch):
    # nine check levels: 24 candidates, enough for four batches of five
    plan, sim, train, fit, log = _setup(monkeypatch, lambda n: 0.1 if n < 30 else 0.0, levels=9)
    res = refine(plan, sim, train, fit, set())
    assert res.stop == "tolerance" and list(res.rounds["training_runs"]) == [10, 15, 20, 25, 30]
    assert list(res.rounds["checked"]) == [False, True, True, True, True]
    # 25 runs are 1.5 x the 15 last optimised on, but the check was made: kept
    assert list(res.rounds["hyperparameters"]) == ["optimised", "re-optimised", "kept", "kept", "kept"]


def test_before_the_check_hyperparameters_are_re_optimised_at_half_as_many_runs_again(monkeypatch):
    # limits that move by 4 % a round never settle, and a 5 % gap is never sure: no check until the budget
    plan, sim, train, fit, log = _setup(monkeypatch, lambda n: 0.02 * (n - 10) if n < 18 else 0.0, budget=8,
                                        batch=2)
    res = refine(plan, sim, train, fit, set())
    # the next batch would pass the budget: the check is due, and it finds the last fit exact
    assert res.stop == "tolerance"
    assert list(res.rounds["training_runs"]) == [10, 12, 14, 16, 18]
    assert list(res.rounds["checked"]) == [False, False, False, False, True]
    # 16 >= 1.5 x 10: re-optimised; 18 < 1.5 x 16: kept
    assert list(res.rounds["hyperparameters"]) == ["optimised", "kept", "kept", "re-optimised", "kept"]
    assert [o for _, o in log["fits"]] == [{}, {"optimize": False}, {"optimize": False}, {"optimize": True},
                                           {"optimize": False}]


def test_a_kind_without_hyperparameters_is_fitted_afresh_every_round(monkeypatch):
    plan, sim, train, fit, log = _setup(monkeypatch, lambda n: 0.1, budget=10)
    monkeypatch.setattr(FakeSurrogate, "refit_options", lambda self, optimize=True: {})
    res = refine(plan, sim, train, fit, set())
    assert set(res.rounds["hyperparameters"]) == {"fitted"}
    assert all(o == {} for _, o in log["fits"])


def test_training_keeps_the_component_columns_and_a_fresh_index(monkeypatch):
    plan, sim, train, fit, log = _setup(monkeypatch, lambda n: 0.1 if n < 20 else 0.0)
    from dataclasses import replace

    plan.study.refine = replace(plan.study.refine, components=("y", "c1"))
    train = train.assign(c1=2.0, junk="x")
    train.index = range(100, 110)
    res = refine(plan, sim, train, fit, set())
    assert list(res.training.columns) == ["a", "s", "y", "c1"]
    assert list(res.training.index) == list(range(len(res.training)))
    assert res.training["c1"].iloc[:10].tolist() == [2.0] * 10
    assert res.training["c1"].iloc[10:].isna().all()  # the fake simulator records no c1


def test_after_the_check_the_next_run_goes_where_the_simulator_disagrees(monkeypatch):
    """Uncertainty grows with a (conservative limit 2 a % low), the surrogate is 20 % off only near
    a = 1: before the check the run goes to high a, after it next to the check point a = 1."""
    plan, sim, train, fit, log = _setup(monkeypatch, lambda n: 0.0, batch=1, budget=2)

    def limit(self, solve, target, side, at, confidence=None):
        a = np.asarray(at["a"], float)
        v = truth(a) * np.where(a < 1.3, 1.2, 1.0)
        if confidence is not None:
            v = v * (1.0 - 0.02 * a)
        return SimpleNamespace(value=v, status=np.array(["inside"] * len(v), dtype=object))

    monkeypatch.setattr(FakeSurrogate, "limit", limit)
    res = refine(plan, sim, train, fit, set())
    assert list(res.rounds["checked"]) == [False, True, True]
    first, second = (b[0]["pa"] for b in sim.batches)
    assert first == 2.875  # the largest uncertainty (the candidates run from 1.125 to 2.875)
    assert second == 1.375  # next to a = 1, whose 20 % error is the largest excess
    # the largest gap of both grids: at the check point a = 3
    assert res.rounds["max_rel_uncertainty"].iloc[0] == pytest.approx(0.06)


@pytest.mark.parametrize("side, end", [("upper", 2.0), ("lower", 10.0)])
def test_a_rounds_uncertainty_is_the_largest_gap_on_either_grid(side, end):
    from doe.refine import _candidate_limits, _check_grid_limits, _largest

    class Rs:
        def limit(self, solve, target, side, at, confidence=None):
            a = np.asarray(at["a"], float)
            v = np.where(a > 2.6, np.nan, 4.0 + a)  # no nominal limit at a = 3
            return SimpleNamespace(value=v if confidence is None else 0.9 * (4.0 + a),
                                   status=np.array(["inside"] * len(a), dtype=object))

    an = Analysis(target=1.0, solve="s", response="y", side=side)
    rf = Refine(grid=grid_points([A], (3,)), grid_levels=(3,), confidence=0.9)
    g = _grids([A], rf, [])
    v, s, (vc, sc), unc_c = _check_grid_limits(Rs(), an, rf, g, S)
    cand = _candidate_limits(Rs(), an, rf, g, S)
    unc_a = cand[2]
    a_c = np.array([c["a"] for c in g.cands])
    assert unc_a == pytest.approx(np.where(a_c > 2.6, np.abs(end - 0.9 * (4.0 + a_c)) / end, 0.1))
    # the check point a = 3 has no nominal limit: it stands at the feasible end
    assert _largest(unc_c, cand) == pytest.approx(max(abs(end - 0.9 * 7.0) / end, float(unc_a.max())))
    assert math.isnan(v[2]) and list(v[:2]) == [5.0, 6.0]
    assert list(vc) == pytest.approx([0.9 * 5.0, 0.9 * 6.0, 0.9 * 7.0])
    # without the candidates (a round that stops after the check does not scan them), the check grid alone
    assert _largest(unc_c, None) == pytest.approx(abs(end - 0.9 * 7.0) / end)
    # with no check points, the candidates alone
    g0 = _Grids([], g.cands, g.Xa, g.step, np.zeros((len(g.cands), 0), bool))
    assert _largest(_check_grid_limits(Rs(), an, rf, g0, S)[3], cand) == pytest.approx(float(unc_a.max()))


def test_the_simulators_failures_of_a_batch_do_not_train(monkeypatch):
    plan, sim, train, fit, log = _setup(monkeypatch, lambda n: 0.1, budget=5)
    original = FakeSim.ensure

    def half_fail(self, points, purpose, label=""):
        out = original(self, points, purpose, label)
        for k in list(out)[::2]:
            out[k] = SimpleNamespace(status="failed", responses={})
        return out

    monkeypatch.setattr(FakeSim, "ensure", half_fail)
    res = refine(plan, sim, train, fit, set())
    assert list(res.rounds["training_runs"]) == [10, 12]  # 2 of the 5 new runs finished
    assert list(res.rounds["refine_runs"]) == [0, 5]  # all 5 count against the budget


def test_a_round_label_gives_the_error_to_two_digits(monkeypatch):
    plan, sim, train, fit, log = _setup(monkeypatch, lambda n: 0.0124 if n < 20 else 0.0)
    res = refine(plan, sim, train, fit, set())
    assert res.stop == "tolerance"
    assert [label for _, label in sim.asked] == ["refine round 1 (uncertainty 5 %)", "refine round 2 (error 1.2 %)"]


def test_candidates_without_a_limit_are_run_at_the_studys_feasible_end(monkeypatch):
    plan, sim, train, fit, log = _setup(monkeypatch, lambda n: 0.1, batch=12, budget=12)

    def limit(self, solve, target, side, at, confidence=None):
        a = np.asarray(at["a"], float)
        v = np.where(a > 2.6, np.nan, truth(a) * (0.95 if confidence is not None else 1.1))
        st = np.where(a > 2.6, "none_feasible", "inside").astype(object)
        return SimpleNamespace(value=v, status=st)

    monkeypatch.setattr(FakeSurrogate, "limit", limit)
    refine(plan, sim, train, fit, set())
    (batch,) = sim.batches  # every candidate once
    ends = {p["pa"]: p["ps"] for p in batch if p["pa"] > 2.6}
    assert ends == {2.625: 2.0, 2.75: 2.0, 2.875: 2.0}  # side "upper": the low end of s


def test_the_nominal_and_conservative_scans_side_by_side_are_each_the_numbers_of_one_alone():
    """Determinism: two scans of one GP in two threads share its kept predictions, and nothing else."""
    from scipy.stats import qmc

    import surrogate
    from doe.refine import _nominal_and_conservative
    from doe.limits import surrogate_limits

    ranges = {"f": (5.0, 30.0), "m": (20.0, 40.0), "a": (0.5, 3.0)}
    x = qmc.scale(qmc.LatinHypercube(d=3, seed=4).random(60), *zip(*ranges.values()))
    d = pd.DataFrame(x, columns=list(ranges))
    d["accel"] = 30.0 + 0.9 * d.m * d.a + 1.2 * d.f
    d["brake"] = 25.0 + 40.0 / (d.f + 15.0) * d.m * d.a
    d["peak"] = np.maximum(d.accel, d.brake)

    def fresh():  # a new surrogate each time: no kept prediction from an earlier call
        return surrogate.fit(d, list(ranges), "peak", kind="maximum", components=["accel", "brake"],
                             coding=ranges, target=120.0, solve="a")

    an = Analysis(target=120.0, solve="a", response="peak", side="upper")
    points = [{"f": f, "m": m} for f in np.linspace(5.0, 30.0, 9) for m in np.linspace(20.0, 40.0, 9)]
    rs = fresh()
    alone = (*surrogate_limits(rs, an, points), *surrogate_limits(fresh(), an, points, confidence=0.95))
    together = _nominal_and_conservative(fresh(), an, points, 0.95)
    for a, b in zip(alone, together):
        if a.dtype == object:  # statuses
            assert list(a) == list(b)
        else:
            assert a.tobytes() == b.tobytes()
    assert np.all(together[2] <= together[0])  # the bound's limit is below the nominal one (side upper)
