"""``doe fit`` keeps factor units: from ``--units`` or from the study.json of a doe run folder."""

from __future__ import annotations

import json

import pytest

import surrogate
from surrogate_cases import HOBM_CODING, face_centred_ccd, hobm_effort
from doe.cli import main

ARGS = ["--factors", "friction,mass,acceleration", "--response", "peak_force"]


def _table(folder):
    d = face_centred_ccd(HOBM_CODING, centre=1)
    d["peak_force"] = hobm_effort(d.friction, d.mass, d.acceleration)
    path = folder / "results.csv"
    d.to_csv(path, index=False)
    return path


def _study_json(folder, units):
    factors = [{"name": f, "units": u, "low": lo, "high": hi}
               for (f, (lo, hi)), u in zip(HOBM_CODING.items(), units)]
    (folder / "study.json").write_text(json.dumps({"study": {"name": "s", "factors": factors}}))


def test_units_option_reaches_the_file_and_the_summary(tmp_path, capsys):
    table, out = _table(tmp_path), tmp_path / "s.json"
    assert main(["fit", str(table), *ARGS, "--units", "friction=N*m, mass=kg,acceleration=m/s^2,peak_force=N",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    rs = surrogate.load(out)
    assert rs.units == {"friction": "N*m", "mass": "kg", "acceleration": "m/s^2", "peak_force": "N"}
    assert rs.response_unit == "N" and "friction [N·m]: 0 .. 20" in text and "mass [kg]" in text


def test_units_come_from_the_study_json_beside_the_table(tmp_path, capsys):
    table, out = _table(tmp_path), tmp_path / "s.json"
    _study_json(tmp_path, ["N*m", "kg", "m/s^2"])
    assert main(["fit", str(table), *ARGS, "--units", "mass=g", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    # --units wins for the factor it names; the study gives the others, and the note says where from
    assert surrogate.load(out).units == {"friction": "N*m", "mass": "g", "acceleration": "m/s^2",
                                         "peak_force": ""}
    assert f"note: units of friction, acceleration from {tmp_path / 'study.json'}" in text


@pytest.mark.parametrize("units, needle", [
    ("mass", "--units item 'mass' must look like name=unit"),
    ("speed=m/s", "--units names 'speed', which is not a factor or the response; allowed: friction, mass, "
                  "acceleration, peak_force"),
    ("mass=kg,mass=g", "--units gives 'mass' twice"),
])
def test_bad_units_are_one_line(tmp_path, capsys, units, needle):
    assert main(["fit", str(_table(tmp_path)), *ARGS, "--units", units]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1 and "Traceback" not in err


def test_an_unreadable_study_json_is_one_line(tmp_path, capsys):
    table = _table(tmp_path)
    (tmp_path / "study.json").write_text("{not json")
    assert main(["fit", str(table), *ARGS]) == 2
    err = capsys.readouterr().err.strip()
    assert "study.json: cannot read the factor units" in err and "--units" in err and len(err.splitlines()) == 1
