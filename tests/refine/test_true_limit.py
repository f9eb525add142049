"""The simulator's own limit follows the first-crossing rule, on responses that turn back."""

from __future__ import annotations

import math

import pytest
from scipy.optimize import brentq

from doe.limits import true_limits
from refine_backend import A_HI, A_LO, dip
from refine_cases import campaign, study_text

POINTS = [{"friction": 10.0, "mass": 30.0}, {"friction": 5.0, "mass": 25.0},
          {"friction": 15.0, "mass": 35.0}]


def first_crossing(f, m):
    """The dip's first crossing of 120 N from the low end, worked out on the closed form."""
    g = lambda a: dip(f, m, a) - 120.0  # noqa: E731
    # the bump's left flank: feasible at 0.5, infeasible at its top (1.4 + 0.01 (f - 10))
    top = 1.4 + 0.01 * (f - 10.0)
    assert g(A_LO) < 0 < g(top)
    return brentq(g, A_LO, top, xtol=1e-14)


def test_the_dip_gives_a_response_that_turns_back():
    # the whole premise: feasible again after the band, so a root-finder on the range
    # ends could land on a later crossing
    for p in POINTS[:2]:
        f, m = p["friction"], p["mass"]
        assert dip(f, m, A_LO) < 120 < dip(f, m, 1.4 + 0.01 * (f - 10)) and dip(f, m, 1.75) < 120


@pytest.mark.parametrize("hints", [None, "good", "beyond"])
def test_first_crossing_upper(tmp_path, hints):
    study = tmp_path / "s.toml"
    study.write_text(study_text())
    # "beyond": a hint past the band (where a naive inversion would put the limit)
    h = {None: None, "good": [first_crossing(p["friction"], p["mass"]) for p in POINTS],
         "beyond": [1.95] * len(POINTS)}[hints]
    with campaign(study, tmp_path / "out") as (plan, camp):
        rows = true_limits(plan, camp, POINTS, hints=h)
    for p, r in zip(POINTS, rows):
        assert r["true_status"] == "inside"
        assert r["true_limit"] == pytest.approx(first_crossing(p["friction"], p["mass"]), abs=1e-5)
        assert r["evaluations"] == len(set(r["keys"])) <= 9 + 2 + 12


def test_first_crossing_lower_mirrors_upper(tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(study_text(mirror=1.0, side="lower"))
    with campaign(study, tmp_path / "out") as (plan, camp):
        rows = true_limits(plan, camp, POINTS)
    for p, r in zip(POINTS, rows):
        assert r["true_status"] == "inside"
        want = A_LO + A_HI - first_crossing(p["friction"], p["mass"])
        assert r["true_limit"] == pytest.approx(want, abs=1e-5)


def test_statuses_all_none_and_failed(tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(study_text(model_extra="fail_above = 1.0"))
    with campaign(study, tmp_path / "out") as (plan, camp):
        (failed,) = true_limits(plan, camp, [{"friction": 10.0, "mass": 30.0}])
    assert failed["true_status"] == "simulation failed: diverged" and math.isnan(failed["true_limit"])
    study.write_text(study_text().replace("target = 120.0", "target = 1000.0"))
    with campaign(study, tmp_path / "o2") as (plan, camp):
        (allf,) = true_limits(plan, camp, [{"friction": 10.0, "mass": 30.0}])
    assert allf["true_status"] == "all_feasible" and allf["true_limit"] == A_HI
    study.write_text(study_text().replace("target = 120.0", "target = 10.0"))
    with campaign(study, tmp_path / "o3") as (plan, camp):
        (none,) = true_limits(plan, camp, [{"friction": 10.0, "mass": 30.0}])
    assert none["true_status"] == "none_feasible" and math.isnan(none["true_limit"])
    assert none["evaluations"] == 9  # the scan, simulated at once, and nothing more


def test_all_points_are_simulated_together_and_any_worker_count_agrees(tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(study_text())
    calls = []
    with campaign(study, tmp_path / "a", workers=2) as (plan, camp):
        ensure = camp.ensure
        camp.ensure = lambda pts, *a, **k: (calls.append(len(pts)), ensure(pts, *a, **k))[1]
        two = true_limits(plan, camp, POINTS)
    with campaign(study, tmp_path / "b", workers=1) as (plan, camp):
        one = true_limits(plan, camp, POINTS)
    assert [r["true_limit"] for r in two] == [r["true_limit"] for r in one]
    # the scan of every point in one call, then one call per root-finding step
    assert calls[0] == 9 * len(POINTS) and len(calls) < 16
