"""Synthetic results folders, laid out as ``doe run`` writes them (docs/outputs.md).

Every response is computed from a known function, so the report's numbers can
be checked against it; nothing here is simulated.
"""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sim_backend.trajectory import TrapezoidalMove

HERE = Path(__file__).resolve().parent

#: the cable-lift CCD's factors: name, unit, low, high (the coded cube)
FACTORS = [("friction", "N*m", 0.5, 5.0), ("mass", "kg", 10.0, 30.0), ("acceleration", "m/s^2", 0.5, 2.5)]
TARGET = 120.0
RESPONSES = ("peak_effort", "peak_effort_motion", "peak_effort_after_stop", "peak_effort_horizontal")

#: the known quadratic, in coded units: intercept, linear, interactions, squares
BETA = {"1": 110.0, "f": -12.0, "m": 15.0, "a": 25.0, "fm": 4.0, "ma": 6.0, "fa": -3.0,
        "ff": 14.0, "mm": 2.0, "aa": 3.0}


def coded(df: pd.DataFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    out = []
    for name, _, lo, hi in FACTORS:
        out.append((df[name].to_numpy(float) - 0.5 * (lo + hi)) / (0.5 * (hi - lo)))
    return tuple(out)


def true_effort(df: pd.DataFrame) -> np.ndarray:
    f, m, a = coded(df)
    b = BETA
    return (b["1"] + b["f"] * f + b["m"] * m + b["a"] * a + b["fm"] * f * m + b["ma"] * m * a
            + b["fa"] * f * a + b["ff"] * f * f + b["mm"] * m * m + b["aa"] * a * a)


def _natural(c: np.ndarray) -> pd.DataFrame:
    cols = {}
    for j, (name, _, lo, hi) in enumerate(FACTORS):
        cols[name] = 0.5 * (lo + hi) + c[:, j] * 0.5 * (hi - lo)
    return pd.DataFrame(cols)


def _study_json(folder: Path, name: str, factors, solve: str, fixed: dict, responses, **analysis) -> None:
    """study.json as the runner writes it: the validated study's to_dict() and its hash."""
    study = {
        "name": name, "description": "synthetic folder of the report tests", "seed": 7,
        "model": "cable_lift_hobm",
        "factors": [{"name": n, "units": u, "low": lo, "high": hi, "parameter": n, "bounds": None}
                    for n, u, lo, hi in factors],
        "fixed": fixed, "responses": list(responses),
        "analysis": {"target": TARGET, "solve": solve, "response": responses[0], **analysis},
    }
    (folder / "study.json").write_text(json.dumps({"study": study, "fingerprint": "f" * 64,
                                                   "study_hash": "a" * 64}))


def _write_timings(folder: Path, n: int) -> None:
    (folder / "timings.json").write_text(json.dumps({
        "phases": {"import": 0.41, "design": 0.02, "simulate": 3.5, "fit": 0.2},
        "runs_simulated": n, "steps_simulated": n * 5000, "workers": 2, "study_hash": "a" * 64}))


def make_ccd_folder(folder: Path, noise: float = 0.8, seed: int = 3) -> Path:
    """A cable-lift CCD folder: design, results (one failed run), validation, limit check, timings."""
    folder.mkdir(parents=True, exist_ok=True)
    alpha = (2 ** 3) ** 0.25
    pts = [list(p) for p in itertools.product((-1.0, 1.0), repeat=3)]
    for j in range(3):
        for s in (-alpha, alpha):
            p = [0.0, 0.0, 0.0]
            p[j] = s
            pts.append(p)
    pts += [[0.0, 0.0, 0.0]] * 4
    c = np.array(pts)
    nat = _natural(c)
    design = pd.concat([pd.DataFrame({"run_id": np.arange(1, len(c) + 1)}), nat,
                        pd.DataFrame({f"{n}_coded": c[:, j] for j, (n, *_) in enumerate(FACTORS)})], axis=1)
    design.to_csv(folder / "design.csv", index=False)
    rng = np.random.default_rng(seed)
    y = true_effort(nat) + noise * rng.standard_normal(len(nat))
    res = design[["run_id", *[f[0] for f in FACTORS]]].copy()
    res["peak_effort"] = y
    res["peak_effort_motion"] = y - 5.0
    res["peak_effort_after_stop"] = 0.6 * y
    res["peak_effort_horizontal"] = 0.3 * y
    res["status"] = "done"
    res["reason"] = ""
    bad = 9  # an axial point fails, as a diverged run would
    res.loc[bad, ["peak_effort", "peak_effort_motion", "peak_effort_after_stop", "peak_effort_horizontal"]] = np.nan
    res.loc[bad, "status"] = "failed"
    res.loc[bad, "reason"] = "MuJoCo warning: BADQACC (1 times)"
    res.to_csv(folder / "results.csv", index=False)

    u = rng.uniform(-1, 1, size=(8, 3))
    vn = _natural(u)
    val = pd.concat([pd.DataFrame({"run_id": np.arange(1, len(u) + 1)}), vn], axis=1)
    val["peak_effort"] = true_effort(vn) + noise * rng.standard_normal(len(vn))
    val["status"] = "done"
    val["reason"] = ""
    val.to_csv(folder / "validation.csv", index=False)
    _study_json(folder, "cable_lift_ccd_synthetic", FACTORS, "acceleration", {"payload_mass": 20.0},
                RESPONSES, fit=True, traces=False)
    _write_timings(folder, len(res))
    return folder


#: (friction, mass) points of the limit check, as [analysis] limit_checks lists them
LIMIT_CHECKS = ({"friction": 1.0, "mass": 15.0}, {"friction": 2.75, "mass": 20.0}, {"friction": 4.5, "mass": 28.0})


def true_limit(friction: float, mass: float) -> float:
    """Largest acceleration in the coded range where the known quadratic equals the target [m/s^2]."""
    (_, _, flo, fhi), (_, _, mlo, mhi), (_, _, alo, ahi) = FACTORS
    f = (friction - 0.5 * (flo + fhi)) / (0.5 * (fhi - flo))
    m = (mass - 0.5 * (mlo + mhi)) / (0.5 * (mhi - mlo))
    b = BETA
    c0 = b["1"] + b["f"] * f + b["m"] * m + b["fm"] * f * m + b["ff"] * f * f + b["mm"] * m * m - TARGET
    roots = np.roots([b["aa"], b["a"] + b["ma"] * m + b["fa"] * f, c0])
    real = [r.real for r in roots if abs(r.imag) < 1e-12 and -1 <= r.real <= 1]
    return 0.5 * (alo + ahi) + max(real) * 0.5 * (ahi - alo)


def fit_surrogate(folder: Path):
    """Fit, validate and limit-check with the project's own surrogate, as the runner does.

    Writes limit_check.csv (true limit from the known quadratic) and
    surrogate.json; returns the fitted surface.
    """
    surrogate = pytest.importorskip("surrogate")
    res = pd.read_csv(folder / "results.csv")
    done = res[res["status"] == "done"]
    coding = {n: (lo, hi) for n, _, lo, hi in FACTORS}
    rs = surrogate.fit(done, [f[0] for f in FACTORS], "peak_effort", coding=coding,
                       units={n: u for n, u, *_ in FACTORS} | {"peak_effort": "N"}, study_hash="a" * 64)
    val = pd.read_csv(folder / "validation.csv")
    rs.validate(val[val["status"] == "done"])
    rows = []
    for point in LIMIT_CHECKS:
        lim = rs.limit("acceleration", target=TARGET, **point)
        t = true_limit(**point)
        rows.append({**point, "true_limit": t, "surrogate_limit": float(lim.value), "error": float(lim.value) - t,
                     "true_status": "inside", "surrogate_status": str(lim.status), "evaluations": 12})
    rs.limit_check = rows
    pd.DataFrame(rows).to_csv(folder / "limit_check.csv", index=False)
    rs.save(folder / "surrogate.json")
    return rs


@pytest.fixture
def ccd_folder(tmp_path):
    folder = make_ccd_folder(tmp_path / "ccd")
    fit_surrogate(folder)
    return folder


@pytest.fixture(scope="session")
def ccd_report(tmp_path_factory):
    """A CCD folder rendered once for the read-only checks, with SVGs: (folder, report.html path)."""
    from doe.report import build_report

    folder = make_ccd_folder(tmp_path_factory.mktemp("ccd") / "ccd")
    fit_surrogate(folder)
    return folder, build_report(folder, svg=True)  # the figures' labels are read from their SVGs


#: oscillation study: one factor, a few levels
FRICTIONS = (0.5, 2.0, 5.0, 10.0)
DT = 0.005


def osc_angles(t: np.ndarray, t_stop: float, friction: float) -> tuple[np.ndarray, np.ndarray]:
    """Link angles: a ramp during the move, then a decaying swing whose decay grows with friction."""
    after = np.clip(t - t_stop, 0.0, None)
    decay = np.exp(-0.4 * friction * after)
    phi1 = 0.3 + 0.05 * np.minimum(t, t_stop) + 0.08 * decay * np.sin(2 * math.pi * 0.7 * after)
    phi2 = -0.6 + 0.02 * np.minimum(t, t_stop) + 0.12 * decay * np.sin(2 * math.pi * 1.1 * after)
    return phi1, phi2


def make_oscillation_folder(folder: Path, move: TrapezoidalMove | None = None,
                            with_trajectory: bool = True) -> tuple[Path, float]:
    """An oscillation_vs_friction folder with traces; returns it and the true stop time [s].

    ``with_trajectory`` also writes ``traces/events.csv`` with each run's
    stop time, as ``doe run`` does for a model that names its events.
    """
    folder.mkdir(parents=True, exist_ok=True)
    move = move or TrapezoidalMove(start=(1.6, 0.2, 0.8), end=(1.6, 1.2, 0.8), acceleration=1.5,
                                   cruise_speed=0.5, dwell=3.0)
    t = np.arange(0.0, move.duration + DT / 2, DT)
    pos, _vel, acc = move.sample(t)
    (folder / "traces").mkdir(exist_ok=True)
    lo, hi = min(FRICTIONS), max(FRICTIONS)
    rows = []
    for i, fr in enumerate(FRICTIONS):
        rid = i + 1
        phi1, phi2 = osc_angles(t, move.motion_time, fr)
        swing = np.hypot(np.gradient(phi1, t), np.gradient(phi2, t))
        fx = 20.0 * fr * (t <= move.motion_time) + 60.0 * swing
        tr = pd.DataFrame({"t": t, "phi1": phi1, "phi2": phi2, "fx": fx, "fy": 0.1 * fx, "fz": 0.0 * t,
                           "payload_x": pos[:, 0], "payload_y": pos[:, 1], "payload_z": pos[:, 2],
                           "payload_ax": acc[:, 0], "payload_ay": acc[:, 1], "payload_az": acc[:, 2],
                           "tip_x": pos[:, 0], "tip_y": pos[:, 1], "tip_z": pos[:, 2] + 0.5})
        tr.to_csv(folder / "traces" / f"{rid}.csv", index=False)
        moving = t <= move.motion_time
        rows.append({"run_id": rid, "friction": fr, "friction_coded": (fr - 0.5 * (lo + hi)) / (0.5 * (hi - lo)),
                     "peak_effort": float(np.abs(fx).max()), "peak_effort_motion": float(np.abs(fx[moving]).max()),
                     "peak_effort_after_stop": float(np.abs(fx[~moving]).max()),
                     "peak_effort_horizontal": float(np.hypot(fx, 0.1 * fx).max()), "status": "done", "reason": ""})
    df = pd.DataFrame(rows)
    if with_trajectory:
        pd.DataFrame({"run_id": df["run_id"], "stop_time": move.motion_time}).to_csv(
            folder / "traces" / "events.csv", index=False)
    df[["run_id", "friction", "friction_coded"]].to_csv(folder / "design.csv", index=False)
    df.drop(columns=["friction_coded"]).to_csv(folder / "results.csv", index=False)
    fixed = {"start": list(move.start), "end": list(move.end), "acceleration": move.acceleration,
             "cruise_speed": move.cruise_speed, "dwell": move.dwell, "payload_mass": 30.0}
    _study_json(folder, "oscillation_vs_friction_synthetic", [("friction", "N*m", lo, hi)], "friction",
                fixed if with_trajectory else {"payload_mass": 30.0}, RESPONSES[:3], fit=False, traces=True)
    _write_timings(folder, len(df))
    return folder, move.motion_time


@pytest.fixture
def osc_folder(tmp_path):
    return make_oscillation_folder(tmp_path / "osc")
