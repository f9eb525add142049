"""The columns of limits.csv and limit_check.csv held to their definitions (docs/outputs.md).

* ``confirmed`` in limits.csv: the refined surrogate's limit is within the tolerance of the
  simulator's **and** both say the same kind of answer (a limit, the whole range, none);
  either alone is not a confirmation.
* ``error`` in limit_check.csv: the surrogate's limit minus the simulator's, in the solve
  factor's unit, so that a positive error is an optimistic (unsafe) surrogate for
  side = "upper". Worked out here on closed forms: a surrogate fitted exactly to a plane
  whose limit is known, against the closed-form dip's first crossing.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import brentq

import surrogate
from doe.limits import limit_checks
from doe.refine import _limits_table
from doe.study import load_study
from refine_backend import A_LO, dip
from refine_cases import campaign, study_text

GRID = [{"friction": 6.0, "mass": 26.0}, {"friction": 9.0, "mass": 30.0}, {"friction": 12.0, "mass": 33.0},
        {"friction": 14.0, "mass": 34.0}]
TAIL = "\n[refine]\nbudget = 12\nbatch = 6\ngrid = [[6.0, 26.0], [9.0, 30.0], [12.0, 33.0], [14.0, 34.0]]\n"


def _plane(f, m, a):
    """A response linear in each factor: its 120 N limit is (120 - 40 - 0.5 f) / (40 m / 30)."""
    return 40.0 + 40.0 * a * m / 30.0 + 0.5 * f


def _plane_limit(f, m):
    return (120.0 - 40.0 - 0.5 * f) * 30.0 / (40.0 * m)


def _plane_surrogate():
    rng = np.random.default_rng(2)
    d = pd.DataFrame({"friction": rng.uniform(5, 15, 30), "mass": rng.uniform(25, 35, 30),
                      "acceleration": rng.uniform(0.5, 3.0, 30)})
    d["peak_effort"] = _plane(d.friction, d.mass, d.acceleration)
    return surrogate.fit(d, ["friction", "mass", "acceleration"], "peak_effort",
                         coding={"friction": (5, 15), "mass": (25, 35), "acceleration": (0.5, 3.0)})


def test_confirmed_needs_both_the_tolerance_and_the_same_kind_of_answer(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(study_text(tail=TAIL))
    study = load_study(path)
    an, rf = study.analysis, study.refine
    assert [dict(p) for p in rf.grid] == GRID and rf.tolerance == 0.01
    # simulator limits and statuses; the surrogate's nominal limits and statuses, one case a row:
    truth = np.array([1.0, 2.0, 1.0, np.nan, 2.0, 1.0])
    truth_status = ["inside", "inside", "inside", "none_feasible", "inside", "inside"]
    nominal = np.array([1.004, 2.004, 1.05, np.nan, 2.1, np.nan])
    status = np.array(["inside", "all_feasible", "inside", "none_feasible", "all_feasible", "none_feasible"],
                      dtype=object)
    grid = (list(rf.grid) * 2)[:6]
    table = _limits_table(_plane_surrogate(), an, rf, study.factor(an.solve), grid,
                          (nominal, status), truth, truth_status)
    # row 0: 0.4 % and both a limit; row 1: the surrogate says the whole range, whose end is 0.2 %
    # from the simulator's limit (one answer read at the end); row 2: both a limit but 5 % apart;
    # row 3: both say no limit (no error to have); row 4: the whole range, 5 % beyond the limit;
    # row 5: no limit where the simulator has one
    assert table["rel_error"].to_numpy()[[0, 1, 2, 4]] == pytest.approx([0.004, 0.002, 0.05, 0.05], rel=1e-9)
    assert table["confirmed"].tolist() == [True, True, False, True, False, False]


CHECKS = [{"friction": 10.0, "mass": 30.0}, {"friction": 6.0, "mass": 27.0}, {"friction": 14.0, "mass": 34.0}]


def test_limit_check_error_is_the_surrogates_limit_minus_the_simulators(tmp_path):
    points = CHECKS
    checks = ", ".join(f"[{p['friction']}, {p['mass']}]" for p in points)
    path = tmp_path / "s.toml"
    path.write_text(study_text(analysis_extra=f"limit_checks = [{checks}]"))
    rs = _plane_surrogate()
    with campaign(path, tmp_path / "out") as (plan, sim):
        rows = limit_checks(plan, sim, rs)
    for p, row in zip(points, rows):
        f, m = p["friction"], p["mass"]
        top = 1.4 + 0.01 * (f - 10.0)  # the dip's bump: its first crossing lies on the left flank
        truth = brentq(lambda a: dip(f, m, a) - 120.0, A_LO, top, xtol=1e-14)
        want = _plane_limit(f, m)
        assert row["true_limit"] == pytest.approx(truth, abs=1e-5)
        assert row["surrogate_limit"] == pytest.approx(want, rel=1e-9)
        # the plane has no bump: its limit lies beyond the dip's first crossing, an optimistic
        # surrogate, and the error says so with its sign
        assert want > truth + 0.05
        assert row["error"] == pytest.approx(want - truth, abs=2e-5)
        assert row["true_status"] == row["surrogate_status"] == "inside"
