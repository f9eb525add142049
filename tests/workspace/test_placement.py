"""HOBM column placement (paper Figs. 6-7) on constructed cases with known optima."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_backend import kinematics
from sim_backend.trajectory import TrapezoidalMove
from sim_backend.workspace import lwr_reach, optimise_column

L1, L2 = 1.4, 1.5


def _task(start, end, column, lwr_base=None):
    move = TrapezoidalMove(start, end, 1.0, 0.5, 0.0)
    t = np.linspace(0.0, move.duration, 101)
    return {
        "hobm": {"base": column, "l1": L1, "l2": L2, "elbow": "left", "z_range": (0.0, 1.5)},
        "lwr": None if lwr_base is None else {"base": lwr_base, "yaw": 0.0},
        "path": {"t": t, "xyz": move.sample(t)[0]},
    }


def test_margin_placement_rescues_the_fig8_radial_move():
    task = _task((2.3, 0.0, 0.27), (2.899, 0.0, 0.27), (0.0, 0.0), lwr_base=(2.6, 0.7, 0.0))
    p = optimise_column(task, objective="margin", seed=1)
    xy = task["path"]["xyz"][:, :2]
    naive = kinematics.singularity_margin(kinematics.inverse(xy, L1, L2, (0.0, 0.0))[1]).min()
    assert p.naive_value == pytest.approx(naive, abs=1e-12)
    # a 0.6 m segment can be kept within r in [2.0, 2.1] of a column beside it: |sin phi2| > 0.99
    assert p.best_value > 0.99 and p.gain > 0.9 and p.success
    phi2 = kinematics.inverse(xy, L1, L2, p.best_base)[1]
    assert kinematics.singularity_margin(phi2).min() == pytest.approx(p.best_value, abs=1e-12)
    assert math.dist(p.best_base, (2.6, 0.7)) >= p.min_clearance


def test_gain_is_zero_when_the_naive_column_is_already_optimal():
    # the shortest path possible, a point at r = sqrt(l1^2 + l2^2): margin exactly 1
    r = math.hypot(L1, L2)
    task = _task((r, -1e-4, 0.5), (r, 1e-4, 0.5), (0.0, 0.0))
    p = optimise_column(task, objective="margin")
    assert p.naive_value == pytest.approx(1.0, abs=1e-8)
    assert p.gain >= 0.0 and p.gain < 1e-8


def test_area_placement_brings_the_column_to_the_lwr():
    # column 3.5 m away: it shares a sliver of the LWR's reach; 1.5 m away it holds it all
    task = _task((0.5, 0.0, 0.5), (0.7, 0.0, 0.5), (-3.5, 0.0), lwr_base=(0.0, 0.0, 0.0))
    p = optimise_column(task, objective="area", seed=0, n_area=2**12)
    full = lwr_reach().area_at(0.5)
    assert p.naive_value < 0.3 * full
    assert p.best_value > 0.95 * full and p.best_value < 1.05 * full
    assert p.gain > 0.6 * full
    assert 1.2 < math.dist(p.best_base, (0.0, 0.0)) < 1.8


def test_placement_is_deterministic_and_stays_on_the_columns_side_of_the_lwr():
    # the coupled study's geometry: the column 2.2 m behind the LWR base; a plateau of
    # equally good placements exists, the nearest one to the naive column is advised
    task = _task((0.6, -0.5, 0.3), (0.6, 0.5, 0.3), (-2.2, -0.2), lwr_base=(0.0, 0.0, 0.0))
    a = optimise_column(task, objective="margin", seed=0)
    b = optimise_column(task, objective="margin", seed=12345)
    assert a == b  # the seed only feeds the area objective's samples
    # never past the LWR's base: the column stays on the naive column's side of it
    axis = np.array([-2.2, -0.2]) / math.hypot(-2.2, -0.2)
    assert np.dot(a.best_base, axis) >= a.min_clearance - 1e-9
    assert a.gain >= 0.0
