"""The fit and inversion commands, driven in-process through doe.cli.main."""

from __future__ import annotations

import numpy as np
import pytest

import surrogate
from surrogate_cases import HOBM_CODING, face_centred_ccd, hobm_effort
from doe.cli import main


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli")
    d = face_centred_ccd(HOBM_CODING, centre=3)
    d["peak_force"] = hobm_effort(d.friction, d.mass, d.acceleration)
    d["status"] = "done"
    d.loc[len(d)] = {"friction": 5.0, "mass": 20.0, "acceleration": 1.0, "peak_force": np.nan,
                     "status": "failed"}
    table = folder / "results.csv"
    d.to_csv(table, index=False)
    done = d[d.status == "done"]
    surrogate.fit(done, list(HOBM_CODING), "peak_force", coding=HOBM_CODING).save(folder / "fitted.json")
    return folder, table


def test_fit_prints_summary_and_writes_json(saved, capsys):
    folder, table = saved
    out = folder / "surrogate.json"
    code = main(["fit", str(table), "--factors", "friction,mass,acceleration", "--response",
                 "peak_force", "--coding", "friction=0:20,mass=10:50,acceleration=0.5:3", "--out", str(out)])
    text = capsys.readouterr().out
    assert code == 0
    assert "1 rows with status != 'done' dropped" in text
    assert "Pred R-Squared" in text and "Lack of fit is not estimable" in text
    rs = surrogate.load(out)
    # three identical deterministic centre runs count once (collapse_replicates, the default)
    assert rs.coding["acceleration"] == (0.5, 3.0) and rs.stats["n"] == 15
    assert len(rs.stats["collapsed_replicates"]["dropped"]) == 2
    assert "2 identical runs counted once" in text


def test_limit_window_optimum_commands(saved, capsys):
    folder, _ = saved
    js = str(folder / "fitted.json")
    rs = surrogate.load(js)
    assert main(["limit", js, "--solve", "acceleration", "--target", "120", "--set", "friction=10",
                 "--set", "mass=30"]) == 0
    text = capsys.readouterr().out
    lim = rs.limit("acceleration", 120.0, friction=10.0, mass=30.0)
    assert f"value:     {lim.value:.10g}" in text and f"status:    {lim.status}" in text
    assert main(["limit", js, "--solve", "acceleration", "--set", "friction=10", "--set", "mass=30",
                 "--confidence", "0.95"]) == 0
    assert "bound:" in capsys.readouterr().out
    assert main(["window", js, "--solve", "friction", "--target", "120", "--set", "mass=30",
                 "--set", "acceleration=1.5"]) == 0
    assert "intervals: [" in capsys.readouterr().out
    assert main(["optimum", js, "--solve", "friction", "--set", "mass=30", "--set", "acceleration=1.5"]) == 0
    opt = rs.optimum("friction", mass=30.0, acceleration=1.5)
    assert f"status:    {opt.status}" in capsys.readouterr().out


@pytest.mark.parametrize("argv,message", [
    (["--solve", "speed", "--set", "friction=1", "--set", "mass=2"], "--solve 'speed' is not a factor"),
    (["--solve", "acceleration", "--set", "frict=1", "--set", "mass=2"], "--set 'frict' is not a factor"),
    (["--solve", "acceleration", "--set", "friction=1"], "missing --set mass=VALUE"),
    (["--solve", "acceleration", "--set", "friction=ten", "--set", "mass=2"],
     "--set friction must be a number, got 'ten'"),
    (["--solve", "acceleration", "--target", "x", "--set", "friction=1", "--set", "mass=2"],
     "--target must be a number, got 'x'"),
])
def test_inversion_errors_are_one_line_exit_2(saved, capsys, argv, message):
    folder, table = saved
    js = folder / "fitted.json"
    assert main(["limit", str(js), *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("doe limit: error: ") and message in err and err.count("\n") == 1


def test_fit_errors(saved, capsys, tmp_path):
    _, table = saved
    assert main(["fit", str(tmp_path / "no.csv"), "--factors", "a", "--response", "y"]) == 2
    assert "no.csv: table not found" in capsys.readouterr().err
    assert main(["fit", str(table), "--factors", "friction,mass", "--response", "peak_force",
                 "--coding", "friction=0-20"]) == 2
    assert "must look like name=low:high" in capsys.readouterr().err
    assert main(["limit", str(tmp_path / "none.json"), "--solve", "a"]) == 2
    assert "none.json: surrogate file not found" in capsys.readouterr().err
