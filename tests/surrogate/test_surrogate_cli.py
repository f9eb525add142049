"""The fit and inversion commands, driven in-process through doe.cli.main."""

from __future__ import annotations

import numpy as np
import pytest

import surrogate
from surrogate_cases import HOBM_CODING, face_centred_ccd, hobm_effort, hobm_truth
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
    # a plain table: every run counts, the three identical centre runs too (as R rsm)
    assert rs.coding["acceleration"] == (0.5, 3.0) and rs.stats["n"] == 17
    assert "collapsed_replicates" not in rs.stats and "identical runs counted once" not in text
    # asked to, they count once (a deterministic simulation's table)
    assert main(["fit", str(table), "--factors", "friction,mass,acceleration", "--response", "peak_force",
                 "--coding", "friction=0:20,mass=10:50,acceleration=0.5:3", "--collapse-replicates",
                 "--out", str(out), "--force"]) == 0  # the file exists: replacing it is asked for
    text = capsys.readouterr().out
    rs = surrogate.load(out)
    assert rs.stats["n"] == 15 and len(rs.stats["collapsed_replicates"]["dropped"]) == 2
    assert "2 identical runs counted once" in text


def _printed(text: str, key: str) -> str:
    (line,) = [ln for ln in text.splitlines() if ln.startswith(key + ":")]
    return line.split(":", 1)[1].strip()


@pytest.fixture(scope="module")
def exact(saved):
    """A surface fitted to the exact quadratic hobm_truth: its limits have closed forms."""
    folder, _ = saved
    d = face_centred_ccd(HOBM_CODING, centre=3)
    d["peak_force"] = hobm_truth(d.friction, d.mass, d.acceleration)
    path = folder / "exact.json"
    surrogate.fit(d, list(HOBM_CODING), "peak_force", coding=HOBM_CODING, response_unit="N").save(path)
    return str(path)


def test_limit_window_optimum_commands_give_the_closed_form_answers(exact, capsys):
    """At 10 significant digits (--digits 10; the default prints 4)."""
    # truth = 40 + 2 f + 0.9 m a + 9 a + 0.12 (f - 8)^2 + 0.004 m^2; at f = 10, m = 30 it is
    # 64.08 + 36 a, so the 120 N limit is a = 55.92 / 36
    assert main(["limit", exact, "--solve", "acceleration", "--target", "120", "--set", "friction=10",
                 "--set", "mass=30", "--digits", "10"]) == 0
    text = capsys.readouterr().out
    assert float(_printed(text, "value")) == pytest.approx(55.92 / 36, rel=1e-9)
    assert _printed(text, "status") == "inside" and _printed(text, "predicted") == "120 N"
    # an exact fit has (almost) no residual: the 95 % bound moves the limit by nothing visible
    assert main(["limit", exact, "--solve", "acceleration", "--target", "120", "--set", "friction=10",
                 "--set", "mass=30", "--confidence", "0.95", "--digits", "10"]) == 0
    text = capsys.readouterr().out
    assert float(_printed(text, "value")) == pytest.approx(55.92 / 36, rel=1e-6)
    assert _printed(text, "bound") == "120 N"
    # at m = 30, a = 1.5: y(f) = 97.6 + 2 f + 0.12 (f - 8)^2 <= 120 for f up to the root of
    # 0.12 f^2 + 0.08 f - 14.72
    assert main(["window", exact, "--solve", "friction", "--target", "120", "--set", "mass=30",
                 "--set", "acceleration=1.5", "--digits", "10"]) == 0
    text = capsys.readouterr().out
    lo, hi = (float(x) for x in _printed(text, "intervals").strip("[]").split(","))
    assert lo == 0.0 and hi == pytest.approx((-0.08 + np.sqrt(0.08**2 + 4 * 0.12 * 14.72)) / 0.24, rel=1e-8)
    # dy/df = 2 + 0.24 (f - 8) > 0 on [0, 20]: the best friction is the low end, y(0) = 105.28 N
    assert main(["optimum", exact, "--solve", "friction", "--set", "mass=30", "--set", "acceleration=1.5", "--digits", "10"]) == 0
    text = capsys.readouterr().out
    assert float(_printed(text, "value")) == 0.0 and _printed(text, "predicted") == "105.28 N"
    assert _printed(text, "status") == "boundary"


def test_limit_on_the_inexact_fit_is_within_its_error_of_the_truth(saved, capsys):
    """The wiggly 'simulator' of the fitted.json: its true limit is the root of hobm_effort itself."""
    from scipy.optimize import brentq

    folder, _ = saved
    assert main(["limit", str(folder / "fitted.json"), "--solve", "acceleration", "--target", "120",
                 "--set", "friction=10", "--set", "mass=30"]) == 0
    value = float(_printed(capsys.readouterr().out, "value"))
    truth = brentq(lambda a: hobm_effort(10.0, 30.0, a) - 120.0, 0.5, 3.0)
    assert abs(value - truth) < 0.05  # m/s^2: the quadratic misses a wiggle of 1.5 N on a 36 N/(m/s^2) slope
    assert value != pytest.approx(truth, abs=1e-6)  # and it really is the fitted surface answering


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


def test_inversion_defaults_to_the_stored_question(saved, capsys, tmp_path):
    folder, table = saved
    out = tmp_path / "q.json"
    assert main(["fit", str(table), "--factors", "friction,mass,acceleration", "--response", "peak_force",
                 "--coding", "friction=0:20,mass=10:50,acceleration=0.5:3", "--target", "110",
                 "--solve", "acceleration", "--side", "upper", "--out", str(out)]) == 0
    capsys.readouterr()
    rs = surrogate.load(out)
    assert (rs.question.target, rs.question.side, rs.question.solve) == (110.0, "upper", "acceleration")
    assert main(["limit", str(out), "--set", "friction=10", "--set", "mass=30", "--digits", "10"]) == 0
    text = capsys.readouterr().out
    lim = rs.limit("acceleration", 110.0, friction=10.0, mass=30.0)
    assert "peak_force <= 110" in text and f"value:     {lim.value:.10g}" in text
    # neither given nor stored: one line, exit 2
    bare = str(folder / "fitted.json")
    assert main(["limit", bare, "--solve", "acceleration", "--set", "friction=1", "--set", "mass=2"]) == 2
    err = capsys.readouterr().err
    assert "--target VALUE is needed" in err and err.count("\n") == 1
    assert main(["window", bare, "--target", "100", "--set", "friction=1", "--set", "mass=2"]) == 2
    assert "--solve FACTOR is needed" in capsys.readouterr().err


def test_fit_gp_kind(saved, capsys, tmp_path):
    _, table = saved
    out = tmp_path / "gp.json"
    assert main(["fit", str(table), "--factors", "friction,mass,acceleration", "--response", "peak_force",
                 "--kind", "gp", "--out", str(out)]) == 0
    assert "Gaussian-process surrogate" in capsys.readouterr().out
    assert surrogate.load(out).kind == "gp"
    assert main(["fit", str(table), "--factors", "friction,mass", "--response", "peak_force",
                 "--kind", "gp", "--transform", "log"]) == 2
    assert "option 'transform' is not known to the gp kind" in capsys.readouterr().err


def test_window_and_optimum_default_to_the_stored_tuned_factor(tmp_path, capsys):
    """A question that tunes friction: ``doe optimum/window`` need no --solve, and answer over friction.

    The response is an exact quadratic, y = (f - 12)^2 + 40 a, so the optimum friction is 12
    wherever the other factors are, and the window for y <= 120 at a = 1.5 is
    12 -+ sqrt(120 - 60).
    """
    d = face_centred_ccd(HOBM_CODING, centre=1)
    d["y"] = (d.friction - 12.0) ** 2 + 40.0 * d.acceleration
    rs = surrogate.fit(d, list(HOBM_CODING), "y", coding=HOBM_CODING,
                       question={"target": 120.0, "side": "upper", "solve": "acceleration", "tune": "friction"})
    path = tmp_path / "s.json"
    rs.save(path)
    assert surrogate.load(path).question.tune == "friction"
    assert main(["optimum", str(path), "--set", "mass=30", "--set", "acceleration=1.5", "--digits", "8"]) == 0
    assert float(_printed(capsys.readouterr().out, "value").split()[0]) == pytest.approx(12.0, abs=1e-5)
    assert main(["window", str(path), "--set", "mass=30", "--set", "acceleration=1.5", "--digits", "8"]) == 0
    lo, hi = (float(x) for x in _printed(capsys.readouterr().out, "intervals").split("]")[0].strip("[").split(","))
    half = np.sqrt(120.0 - 60.0)
    assert (lo, hi) == pytest.approx((max(0.0, 12.0 - half), min(20.0, 12.0 + half)), abs=1e-5)
    # a limit still solves for the question's solve factor
    assert main(["limit", str(path), "--set", "mass=30", "--set", "friction=12", "--digits", "8"]) == 0
    assert float(_printed(capsys.readouterr().out, "value").split()[0]) == pytest.approx(3.0, abs=1e-5)
