"""The numbers docs/coupled.md prints are the model's, to the digits printed.

The table "Results at the defaults", the peak |F_H|, the singularity margins of
the nominal path and of the DOE's corners are read from the document itself,
so a changed model or an edited document that disagree fail here.
"""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import numpy as np
import pytest

from sim_backend import coupled, coupled_method

DOC = (Path(__file__).resolve().parents[2] / "docs" / "coupled.md").read_text()


def _agrees(printed: str, value: float) -> bool:
    """``value`` rounds to ``printed`` (its decimals; '≈3500' to its two significant digits)."""
    text = printed.strip().lstrip("≈")
    if printed.strip().startswith("≈"):
        digits = len(text.rstrip("0"))
        step = 10 ** (len(text) - digits)
        return abs(value - float(text)) <= 0.5 * step
    decimals = len(text.split(".")[1]) if "." in text else 0
    return abs(value - float(text)) <= 0.5 * 10 ** -decimals + 1e-12


@pytest.fixture(scope="module")
def nominal():
    return coupled_method.coupled_torques({})


def test_results_table_at_the_defaults(nominal):
    section = DOC.split("## Results at the defaults")[1].split("##")[0]
    assert "payload 20 kg, t_f = 2 s" in DOC
    assert coupled_method.PARAMETERS["payload_mass"].default == 20.0 and coupled_method.PARAMETERS["t_final"].default == 2.0
    rows = re.findall(r"^\| (\d) \| ([^|]+) \| ([^|]+) \| ([^|]+) \|$", section, flags=re.M)
    assert [int(r[0]) for r in rows] == [1, 2, 3, 4, 5, 6]
    without = np.abs(nominal.tau_lm).max(axis=0)
    with_ = np.abs(nominal.tau).max(axis=0)
    for j, a, b, ratio in rows:
        i = int(j) - 1
        assert _agrees(a, without[i]), (j, a, without[i])
        assert _agrees(b, with_[i]), (j, b, with_[i])
        if ratio.strip() != "—":
            assert _agrees(ratio, with_[i] / without[i]), (j, ratio, with_[i] / without[i])
        else:
            assert with_[i] < 1e-9 and without[i] < 1e-9  # joint 6: the payload lies on its axis


def test_peak_hobm_force_and_the_margins_the_text_states(nominal):
    (force,) = re.findall(r"\|F_H\| up to (\d+) N", DOC)
    assert _agrees(force, np.linalg.norm(nominal.force_hobm, axis=1).max())
    (nominal_margin,) = re.findall(r'elbow "right": \|sin φ2\| ≥ ([\d.]+) on the path', DOC)
    assert nominal.margin.min() >= float(nominal_margin) and _agrees(nominal_margin, nominal.margin.min())
    (corner_margin,) = re.findall(r"All corners are feasible \(\|sin φ2\| ≥ ([\d.]+)\)", DOC)
    b = coupled.CoupledBackend()
    prepared = b.prepare({})
    pts = [{"payload_mass": m, "t_final": t, "hobm_base_dx": x}
           for m, t, x in itertools.product((10.0, 40.0), (1.5, 3.0), (-0.3, 0.3))]
    outs = b.run_batch(prepared, pts)
    assert all(o.status == "done" for o in outs)
    worst = min(o.responses["min_hobm_margin"] for o in outs)
    assert worst >= float(corner_margin) and _agrees(corner_margin, worst)


def test_flange_arc_the_text_states():
    (radius, height) = re.findall(r"horizontal arc of radius ([\d.]+) m at z = ([\d.]+) m", DOC)[0]
    _, xyz = coupled_method.lwr_path(coupled_method.resolve({}))
    assert _agrees(radius, np.hypot(xyz[0, 0], xyz[0, 1])) and _agrees(height, xyz[0, 2])
