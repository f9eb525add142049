"""Numbers on the command line in every form, and fixed values that share a name with an argument ."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from doe.cli import main


@pytest.fixture
def negative_surface(tmp_path):
    """A quadratic y = -1e6 + 4e5 a + 1e5 b^2 fitted exactly over a, b in [-1, 1]."""
    g = np.linspace(-1.0, 1.0, 5)
    a, b = (v.ravel() for v in np.meshgrid(g, g))
    pd.DataFrame({"a": a, "b": b, "y": -1e6 + 4e5 * a + 1e5 * b**2}).to_csv(tmp_path / "t.csv", index=False)
    out = tmp_path / "s.json"
    assert main(["fit", str(tmp_path / "t.csv"), "--factors", "a,b", "--response", "y", "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize("target, b", [("-1e6", "-0.0"), ("-1.0E6", "-0e0"), ("-1000000", "0")])
def test_negative_numbers_in_exponent_form_are_values(negative_surface, capsys, target, b):
    capsys.readouterr()
    assert main(["limit", str(negative_surface), "--solve", "a", "--target", target, "--set", f"b={b}"]) == 0
    out = capsys.readouterr().out
    value = float(out.split("value:", 1)[1].split()[0])
    assert value == pytest.approx(0.0, abs=1e-6)  # -1e6 + 4e5 a = -1e6 at a = 0 (b = 0)


def test_a_negative_set_value_in_exponent_form(negative_surface, capsys):
    capsys.readouterr()
    assert main(["limit", str(negative_surface), "--solve", "a", "--target", "-9e5", "--set", "b=-1e0"]) == 0
    value = float(capsys.readouterr().out.split("value:", 1)[1].split()[0])
    assert value == pytest.approx(0.0, abs=1e-6)  # -1e6 + 4e5 a + 1e5 = -9e5 at a = 0


def test_an_unknown_option_is_still_an_option(negative_surface, capsys):
    with pytest.raises(SystemExit) as e:
        main(["limit", str(negative_surface), "--target", "-e6"])
    assert e.value.code == 2


@pytest.mark.parametrize("other", ["target", "name"])
def test_a_factor_named_like_an_argument_never_crashes(tmp_path, capsys, other):
    """With the surrogate's at= the value reaches the method; without it, one line (never a TypeError)."""
    g = np.linspace(0.0, 1.0, 5)
    a, b = (v.ravel() for v in np.meshgrid(g, g))
    pd.DataFrame({"a": a, other: b, "y": 1 + a + b**2}).to_csv(tmp_path / "t.csv", index=False)
    out = tmp_path / "s.json"
    assert main(["fit", str(tmp_path / "t.csv"), "--factors", f"a,{other}", "--response", "y", "--out", str(out)]) == 0
    capsys.readouterr()
    code = main(["limit", str(out), "--solve", "a", "--target", "2", "--set", f"{other}=0.5"])
    err = capsys.readouterr()
    if code == 0:
        assert float(err.out.split("value:", 1)[1].split()[0]) == pytest.approx(0.75, abs=1e-6)
    else:
        assert code == 2 and len(err.err.strip().splitlines()) == 1 and "Traceback" not in err.err
