"""cable_lift_lwr's refusals and the ratings' effect on the limit."""

from __future__ import annotations

import pytest
from scipy.optimize import brentq

from sim_backend.cable_lift_lwr import CableLiftLwrBackend
from sim_backend.errors import ParameterError, TrajectoryError

FAST = {"cruise_speed": 2.0, "dwell": 1.0}


def test_a_path_out_of_reach_is_refused_in_one_line():
    b = CableLiftLwrBackend()
    # beside the start, the end 2.3 m away: the arm stretches (a singularity), then falls short
    near_start = [1.0, 1.3, 1.0]
    with pytest.raises(TrajectoryError, match="near an LWR singularity at s = 0.964 m"):
        b.prepare({"lwr_base": near_start})
    with pytest.raises(TrajectoryError, match=r"leaves the LWR's reach at s = \d") as exc:
        b.prepare({"lwr_base": near_start, "lwr_singularity_margin": 0.0})
    assert "\n" not in str(exc.value)
    with pytest.raises(TrajectoryError, match="out of the LWR's reach"):
        b.prepare({"lwr_base": [4.0, 0.0, 1.0]})


def test_paths_near_an_lwr_or_a_hobm_singularity_are_refused():
    b = CableLiftLwrBackend()
    with pytest.raises(TrajectoryError, match=r"near an LWR singularity .* < lwr_singularity_margin = 0.2"):
        b.prepare({"lwr_singularity_margin": 0.2})  # the shipped path's smallest margin is 0.062
    with pytest.raises(TrajectoryError, match="HOBM singularity"):
        b.prepare({"min_margin": 0.99})


@pytest.mark.parametrize("value, why", [([330.0, 330.0, 150.0, 56.0, 56.0, 0.0], "6 positive numbers"),
                                        ([330.0, 330.0], "a list of 6 numbers")])
def test_a_bad_rating_is_one_line_naming_the_key(value, why):
    with pytest.raises(ParameterError, match=rf"rated_torque = .* is not allowed; expected {why}") as exc:
        CableLiftLwrBackend().prepare({"rated_torque": value})
    assert exc.value.key == "rated_torque"


def _limit(wrist: float) -> float:
    """The simulator's own acceleration limit at friction 15 N*m, 30 kg, for a wrist rating [N*m]."""
    b = CableLiftLwrBackend()
    rating = [330.0, 330.0, 150.0, wrist, wrist, wrist]

    def excess(acc):
        o = b.simulate({**FAST, "friction": 15.0, "payload_mass": 30.0, "acceleration": acc,
                        "rated_torque": rating})
        return o.responses["peak_torque_utilisation"] - 1.0

    return brentq(excess, 0.3, 2.0, xtol=1e-4)


def test_a_lower_wrist_rating_can_only_lower_the_limit():
    limits = [_limit(w) for w in (14.0, 11.0, 9.0)]
    assert limits[0] > limits[1] > limits[2]
    # utilisation is |tau| / rating: with the wrist limiting, the utilisation scales as 1 / rating
    b = CableLiftLwrBackend()
    r = [b.simulate({**FAST, "friction": 15.0, "payload_mass": 30.0, "acceleration": 1.2,
                     "rated_torque": [330.0, 330.0, 150.0, w, w, w]}).responses for w in (56.0, 28.0)]
    assert r[1]["torque_utilisation4"] == pytest.approx(2 * r[0]["torque_utilisation4"], rel=1e-12)
    assert r[1]["peak_torque_utilisation"] >= r[0]["peak_torque_utilisation"]
