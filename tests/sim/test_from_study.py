"""``Model.from_study``: one point under a study's conditions gives the study's own numbers."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim_backend.cable_lift import CableLiftBackend
from sim_backend.errors import ParameterError

REPO = Path(__file__).resolve().parents[2]
STUDY = REPO / "studies" / "cable_lift_ccd.toml"


def test_a_point_under_the_studys_conditions_is_the_campaigns_run():
    """The same point through the campaign's own preparation of the study, bit for bit."""
    from doe.campaign.plan import prepare_design

    plan = prepare_design(STUDY)
    point = {"friction": 30.0, "payload_mass": 30.0, "acceleration": 1.2}
    (want,) = plan.backend.run_batch(plan.prepared, [point])
    got = CableLiftBackend.from_study(STUDY).simulate(point)
    assert got.status == want.status == "done"
    assert got.responses == want.responses
    # the model's own defaults are another path and cruise speed: another answer
    plain = CableLiftBackend().simulate(point)
    assert abs(plain.responses["peak_effort"] - want.responses["peak_effort"]) > 1.0


def test_a_study_of_another_model_or_an_unknown_key_is_one_line(tmp_path):
    other = tmp_path / "other.toml"
    other.write_text('[study]\nmodel = "coupled_lwr"\n')
    with pytest.raises(ParameterError, match="not 'cable_lift_hobm'"):
        CableLiftBackend.from_study(other)
    bad = tmp_path / "bad.toml"
    bad.write_text('[study]\nmodel = "cable_lift_hobm"\n[trajectory]\ncruise_sped = 2.0\n')
    with pytest.raises(ParameterError, match="cruise_sped"):
        CableLiftBackend.from_study(bad)
    with pytest.raises(ParameterError, match="cannot read"):
        CableLiftBackend.from_study(tmp_path / "missing.toml")
