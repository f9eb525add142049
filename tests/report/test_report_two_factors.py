"""A study of any two factors gets limit and window sections that make sense.

The responses are a known quadratic in coded units, fitted exactly, so the
report's limits, windows and optima are checked against their closed forms.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd
import pytest

from doe.report import build_report
from doe.report import fig_surface as fs
from htmltables import frame, number
from report_folders import TARGET, _study_json, _write_timings

#: y = 110 - 12 f + 25 a + 14 f^2 + 3 a^2 - 3 f a in coded friction f and acceleration a
FRICTION = ("friction", "N*m", 0.5, 5.0)
ACCEL = ("acceleration", "m/s^2", 0.5, 2.5)
MASS = ("mass", "kg", 10.0, 30.0)


def _coded(v, lo, hi):
    return (np.asarray(v, float) - 0.5 * (lo + hi)) / (0.5 * (hi - lo))


def _natural(c, lo, hi):
    return 0.5 * (lo + hi) + np.asarray(c, float) * 0.5 * (hi - lo)


def effort(u, a):
    return 110.0 - 12.0 * u + 25.0 * a + 14.0 * u * u + 3.0 * a * a - 3.0 * u * a


def _folder(tmp_path, factors, solve, tune):
    import surrogate

    folder = tmp_path / "two"
    folder.mkdir()
    alpha = math.sqrt(2.0)
    pts = [list(p) for p in itertools.product((-1.0, 1.0), repeat=2)]
    pts += [[-alpha, 0.0], [alpha, 0.0], [0.0, -alpha], [0.0, alpha], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]
    c = np.array(pts)
    names = [f[0] for f in factors]
    design = pd.DataFrame({"run_id": np.arange(1, len(c) + 1)})
    for j, (n, _, lo, hi) in enumerate(factors):
        design[n] = _natural(c[:, j], lo, hi)
    for j, (n, *_) in enumerate(factors):
        design[f"{n}_coded"] = c[:, j]
    design.to_csv(folder / "design.csv", index=False)
    res = design[["run_id", *names]].copy()
    res["peak_effort"] = effort(c[:, 0], c[:, 1])
    res["status"], res["reason"] = "done", ""
    res.to_csv(folder / "results.csv", index=False)
    _study_json(folder, "two_factors", factors, solve, {"payload_mass": 20.0}, ("peak_effort",),
                fit=True, traces=False, tune=tune, side="upper")
    _write_timings(folder, len(res))
    rs = surrogate.fit(res, names, "peak_effort", coding={n: (lo, hi) for n, _, lo, hi in factors},
                       units={n: u for n, u, *_ in factors} | {"peak_effort": "N"}, target=TARGET, solve=solve)
    rs.save(folder / "surrogate.json")
    return folder, rs


def _limit_a(u):
    """Largest coded acceleration in [-1, 1] with effort(u, a) <= TARGET at friction u (first crossing)."""
    roots = np.roots([3.0, 25.0 - 3.0 * u, 110.0 - 12.0 * u + 14.0 * u * u - TARGET])
    real = sorted(r.real for r in roots if abs(r.imag) < 1e-12 and -1.0 <= r.real <= 1.0)
    return real[0] if real else (1.0 if effort(u, 1.0) <= TARGET else -1.0)


def test_friction_and_acceleration(tmp_path):
    """Solve acceleration, tune friction: the limit curve, the window at each acceleration and the
    range of acceleration where a friction window exists, all in closed form."""
    folder, rs = _folder(tmp_path, [FRICTION, ACCEL], "acceleration", "friction")
    html = build_report(folder).read_text()
    drawn = {p.stem for p in (folder / "figures").glob("*.png")}
    assert {"limit_vs_friction", "window_friction", "window_range_friction"} <= drawn
    assert "limit_map" not in drawn  # one curve only: no second factor to map over
    grid = frame(html, "limit-grid")
    u = _coded(grid["friction [N·m]"].map(number), *FRICTION[2:])
    np.testing.assert_allclose(grid["acceleration limit [m/s²]"].map(number),
                               _natural([_limit_a(x) for x in u], *ACCEL[2:]), rtol=1e-5)

    # the window exists where min over friction of the effort is <= target: with the optimum
    # u* = (12 + 3 a) / 28 inside [-1, 1], 110 + 25 a + 3 a^2 - (12 + 3 a)^2 / 56 = TARGET
    r = fs.roles(rs.factors, "acceleration", "upper", "friction")
    roots = np.roots([3.0 - 9.0 / 56.0, 25.0 - 72.0 / 56.0, 110.0 - 144.0 / 56.0 - TARGET])
    a_edge = max(x.real for x in roots if abs(x.imag) < 1e-12 and -1 <= x.real <= 1)
    spans = fs.window_exists(rs, r, TARGET)
    assert len(spans) == 1
    np.testing.assert_allclose(spans[0], (ACCEL[2], _natural(a_edge, *ACCEL[2:])), rtol=1e-7)
    assert "Friction window across the acceleration range" in html
    across = frame(html, "window-across")
    a = _coded(across["acceleration [m/s²]"].map(number), *ACCEL[2:])
    np.testing.assert_allclose(_coded(across["optimal friction [N·m]"].map(number), *FRICTION[2:]),
                               (12.0 + 3.0 * a) / 28.0, atol=1e-5)
    has = across["feasible friction window [N·m]"] != "none"
    np.testing.assert_array_equal(has.to_numpy(), a <= a_edge)


def test_mass_and_acceleration(tmp_path):
    """Solve acceleration over mass, nothing to tune: a limit section with one curve, no window."""
    folder, rs = _folder(tmp_path, [MASS, ACCEL], "acceleration", None)
    html = build_report(folder).read_text()
    drawn = {p.stem for p in (folder / "figures").glob("*.png")}
    assert "limit_vs_mass" in drawn
    assert not any(n.startswith("window") for n in drawn)
    assert 'id="window"' not in html and "Best mass" not in html
    grid = frame(html, "limit-grid")
    u = _coded(grid["mass [kg]"].map(number), *MASS[2:])
    np.testing.assert_allclose(grid["acceleration limit [m/s²]"].map(number),
                               _natural([_limit_a(x) for x in u], *ACCEL[2:]), rtol=1e-5)
