"""``--json``, grids of ``--set`` values and negative numbers on the command line.

The surrogate is fitted exactly to a known quadratic with a factor whose range
is negative, so every printed limit, window and optimum has a closed form.
"""

from __future__ import annotations

import contextlib
import io
import itertools
import json
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from doe.cli import main

REPO = __import__("pathlib").Path(__file__).resolve().parents[2]
CCD = REPO / "studies" / "cable_lift_ccd.toml"


def effort(x, a):
    """Known response over x in [-4, -2] (centre -3) and a in [0, 2]: y = 100 + 10 u + 20 a + 5 u^2, u = x + 3."""
    u = np.asarray(x, float) + 3.0
    return 100.0 + 10.0 * u + 20.0 * np.asarray(a, float) + 5.0 * u * u


def limit_a(x, target):
    """Largest a in [0, 2] with effort <= target (linear in a)."""
    return np.clip((target - effort(x, 0.0)) / 20.0, 0.0, 2.0)


def run(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    folder = tmp_path_factory.mktemp("json")
    x, a = np.meshgrid([-4.0, -3.0, -2.0], [0.0, 1.0, 2.0])
    df = pd.DataFrame({"x": x.ravel(), "a": a.ravel()})
    df["y"] = effort(df["x"], df["a"])
    path = folder / "table.csv"
    df.to_csv(path, index=False)
    return path


@pytest.fixture(scope="module")
def surrogate_file(table):
    out = table.parent / "s.json"
    code, _, err = run("fit", table, "--factors", "x,a", "--response", "y", "--coding", "x=-4:-2,a=0:2",
                       "--target", "125", "--solve", "a", "--out", out)
    assert code == 0, err
    return out


def test_fit_json_is_the_saved_document(table, tmp_path):
    out = tmp_path / "s.json"
    code, text, _ = run("fit", table, "--factors", "x,a", "--response", "y", "--coding", "x=-4:-2,a=0:2",
                        "--json", "--out", out)
    assert code == 0
    doc = json.loads(text)
    saved = json.loads(out.read_text())
    doc.pop("created", None), saved.pop("created", None)
    assert doc == saved
    assert [f["name"] for f in doc["factors"]] == ["x", "a"]


def test_limit_json_and_negative_numbers(surrogate_file):
    code, text, err = run("limit", surrogate_file, "--set", "x=-3.5", "--json")
    assert code == 0, err
    doc = json.loads(text)
    assert doc["at"] == {"x": -3.5} and doc["target"] == 125.0 and doc["solve"] == "a"
    np.testing.assert_allclose(doc["value"], limit_a(-3.5, 125.0), rtol=1e-9)
    np.testing.assert_allclose(doc["predicted"], 125.0, rtol=1e-9)
    assert doc["status"] == "inside"
    # a negative target in exponent form is a value, not an option
    code, text, err = run("limit", surrogate_file, "--set", "x=-3", "--target", "-1e6", "--json")
    assert code == 0, err
    doc = json.loads(text)
    assert doc["target"] == -1e6 and doc["value"] is None and doc["status"] == "none_feasible"


def test_limit_over_a_grid_table_and_json(surrogate_file):
    code, text, err = run("limit", surrogate_file, "--set", "x=-4:-2:5", "--target", "130", "--json")
    assert code == 0, err
    docs = json.loads(text)
    xs = np.linspace(-4.0, -2.0, 5)
    assert [d["at"]["x"] for d in docs] == pytest.approx(xs)
    np.testing.assert_allclose([d["value"] for d in docs], limit_a(xs, 130.0), rtol=1e-9)
    code, text, _ = run("limit", surrogate_file, "--set", "x=-4,-3,-2", "--target", "130")
    assert code == 0
    lines = text.splitlines()
    # title, header, 3 rows, the check line
    assert "over a grid of 3 points" in lines[0] and len(lines) == 6 and lines[-1].startswith("check: unverified")
    for line, x in zip(lines[2:], (-4.0, -3.0, -2.0)):
        cells = line.split()
        assert float(cells[0]) == x
        assert float(cells[1]) == pytest.approx(float(limit_a(x, 130.0)), rel=1e-5)


def test_window_and_optimum_json(surrogate_file):
    # window of x at a = 1: 100 + 10 u + 20 + 5 u^2 <= 125  <=>  u^2 + 2 u - 1 <= 0  <=>  u in [-1 - √2, -1 + √2]
    code, text, err = run("window", surrogate_file, "--solve", "x", "--set", "a=1", "--json")
    assert code == 0, err
    doc = json.loads(text)
    assert doc["intervals"] == [[pytest.approx(-4.0), pytest.approx(-3.0 - 1.0 + np.sqrt(2.0))]]
    # optimum over a grid of a: the vertex u = -1 (x = -4) is the range's end, for every a
    code, text, err = run("optimum", surrogate_file, "--solve", "x", "--set", "a=0,1,2", "--json")
    assert code == 0, err
    docs = json.loads(text)
    assert [d["value"] for d in docs] == pytest.approx([-4.0] * 3)
    np.testing.assert_allclose([d["predicted"] for d in docs], effort(-4.0, [0.0, 1.0, 2.0]))


@pytest.mark.parametrize("bad, message", [("x=-4:-2", "lo:hi:n"), ("x=-4,,-2", "v1,v2"),
                                          ("x=-4:-2:many", "whole number"), ("x=1e400", "finite")])
def test_malformed_grid_is_one_line(surrogate_file, bad, message):
    code, text, err = run("limit", surrogate_file, "--set", bad)
    assert code == 2 and text == ""
    assert err.count("\n") == 1 and message in err


def test_simulate_json_and_grid():
    code, text, err = run("simulate", CCD, "--set", "friction=20", "--set", "mass=30", "--json")
    assert code == 0, err
    one = json.loads(text)
    assert one["status"] == "done" and one["units"]["peak_effort"] == "N"
    code, text, err = run("simulate", CCD, "--set", "friction=20", "--set", "mass=20,30", "--json")
    assert code == 0, err
    docs = json.loads(text)
    assert [d["set"] for d in docs] == [{"friction": 20.0, "mass": 20.0}, {"friction": 20.0, "mass": 30.0}]
    assert docs[1]["responses"] == one["responses"]  # the same point simulated alone
    assert docs[0]["responses"]["peak_effort"] < docs[1]["responses"]["peak_effort"]  # lighter payload


@pytest.mark.skipif(shutil.which("jq") is None, reason="jq not installed")
def test_jq_reads_the_json(surrogate_file):
    out = subprocess.run([sys.executable, "-m", "doe", "limit", str(surrogate_file), "--set", "x=-4:-2:3",
                          "--json"], capture_output=True, text=True, check=True, cwd=REPO,
                         env={**__import__("os").environ, "PYTHONPATH": str(REPO)})
    jq = subprocess.run(["jq", "-r", ".[] | .value"], input=out.stdout, capture_output=True, text=True, check=True)
    np.testing.assert_allclose([float(v) for v in jq.stdout.split()], limit_a(np.array([-4.0, -3.0, -2.0]), 125.0))


@pytest.mark.parametrize("command", ["simulate", "fit", "limit", "window", "optimum", "workspace", "run",
                                     "design", "report", "init"])
def test_help_is_plain_text(command):
    """No reST markup in a terminal, no response that does not exist; limit names both sides."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    text = buf.getvalue()
    for markup in ("``", ":func:", ":class:", ":meth:", ":data:", "peak_force "):
        assert markup not in text, (command, markup)
    if command == "limit":
        assert "smallest" in text and "--side lower" in text
