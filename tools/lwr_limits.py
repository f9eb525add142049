"""The simulator's own acceleration limits of cable_lift_lwr on a friction x mass grid, and the 120 N proxy's.

For every grid point the first crossing, from the low end of the acceleration range, of

* ``peak_torque_utilisation = target`` (every LWR joint at or below target x its rating), and
* ``peak_effort = 120 N`` (the paper's proxy, ``cable_lift_hobm``'s default target),

found by a scan of the range (``--step``) and bisection of the first bracket (to ``--xtol``),
all with the model itself (no surrogate). At each torque limit it prints the limiting joint,
its phase and every joint's utilisation. The fixed parameters are those of
``studies/cable_lift_lwr.toml``. This is where the numbers of docs/cable_lift_lwr.md come from.

Usage: ``python tools/lwr_limits.py [--levels 5] [--low 0.6] [--high 2.0] [--target 1.0]
[--rated-torque 330,330,150,56,56,56] [--csv out.csv]``.
"""

from __future__ import annotations

import argparse
import math
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd

from sim_backend.cable_lift import CableLiftBackend
from sim_backend.cable_lift_lwr import CableLiftLwrBackend
from sim_backend.cable_lift_lwr_method import PHASES

STUDY = Path(__file__).resolve().parents[1] / "studies" / "cable_lift_lwr.toml"


def first_crossings(backend, prepared, points, response: str, target: float, low: float, high: float,
                    step: float, xtol: float, nthread: int) -> list[float]:
    """First acceleration in [low, high] where ``response`` reaches ``target`` per point; inf if none."""
    grid = np.linspace(low, high, int(round((high - low) / step)) + 1)
    runs = backend.run_batch(prepared, [{**p, "acceleration": float(a)} for p in points for a in grid], nthread)
    values = np.array([o.responses[response] for o in runs]).reshape(len(points), grid.size)
    lo, hi = np.full(len(points), np.nan), np.full(len(points), np.nan)
    out = [math.inf] * len(points)
    for i, row in enumerate(values):
        above = np.flatnonzero(row > target)
        if above.size == 0:
            continue
        k = int(above[0])
        if k == 0:
            out[i] = low  # infeasible at the low end already
            continue
        lo[i], hi[i] = grid[k - 1], grid[k]
    todo = [i for i in range(len(points)) if np.isfinite(lo[i])]
    while todo and max(hi[i] - lo[i] for i in todo) > xtol:
        mid = {i: 0.5 * (lo[i] + hi[i]) for i in todo}
        runs = backend.run_batch(prepared, [{**points[i], "acceleration": mid[i]} for i in todo], nthread)
        for i, o in zip(todo, runs):
            if o.responses[response] > target:
                hi[i] = mid[i]
            else:
                lo[i] = mid[i]
    for i in todo:
        out[i] = float(lo[i])
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", type=int, default=5)
    ap.add_argument("--low", type=float, default=0.6)
    ap.add_argument("--high", type=float, default=2.0)
    ap.add_argument("--step", type=float, default=0.05)
    ap.add_argument("--xtol", type=float, default=2e-4)
    ap.add_argument("--target", type=float, default=1.0)
    ap.add_argument("--rated-torque", default=None, help="six ratings [N*m], comma-separated")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--csv", default=None)
    args = ap.parse_args(argv)

    study = tomllib.loads(STUDY.read_text())
    fixed = {**study["model"], **study["trajectory"]}
    if args.rated_torque:
        fixed["rated_torque"] = [float(x) for x in args.rated_torque.split(",")]
    ranges = {f["parameter"]: (f["low"], f["high"]) for f in study["factors"]}
    backend = CableLiftLwrBackend()
    prepared = backend.prepare(fixed)
    friction = np.linspace(*ranges["friction"], args.levels)
    mass = np.linspace(*ranges["payload_mass"], args.levels)
    points = [{"friction": float(f), "payload_mass": float(m)} for f in friction for m in mass]
    proxy = CableLiftBackend.analysis_defaults.target
    common = dict(low=args.low, high=args.high, step=args.step, xtol=args.xtol, nthread=args.threads)
    torque = first_crossings(backend, prepared, points, "peak_torque_utilisation", args.target, **common)
    effort = first_crossings(backend, prepared, points, "peak_effort", proxy, **common)
    at = [min(a, args.high) for a in torque]
    runs = backend.run_batch(prepared, [{**p, "acceleration": a} for p, a in zip(points, at)], args.threads)
    rows = []
    for p, a_t, a_f, o in zip(points, torque, effort, runs):
        r = o.responses
        rows.append({
            "friction [N*m]": p["friction"], "mass [kg]": p["payload_mass"],
            "torque limit [m/s^2]": a_t, "120 N limit [m/s^2]": a_f,
            "proxy error [%]": 100.0 * (a_f / a_t - 1.0) if math.isfinite(a_t) and math.isfinite(a_f) else math.nan,
            "at [m/s^2]": at[len(rows)],
            "limiting joint": int(r["limiting_joint"]), "phase": PHASES[int(r["limiting_phase"]) - 1],
            **{f"u{i}": r[f"torque_utilisation{i}"] for i in range(1, 7)},
            "speed util.": r["peak_speed_utilisation"], "peak effort [N]": r["peak_effort"],
        })
    table = pd.DataFrame(rows)
    print(f"ratings {prepared.resolved['rated_torque']} N*m, target {args.target:g}; acceleration "
          f"{args.low:g}-{args.high:g} m/s^2 (inf: no crossing in the range); utilisations u_i at the torque "
          "limit (at the top of the range where there is none)")
    with pd.option_context("display.width", 250, "display.max_columns", 30, "display.float_format", "{:.4g}".format):
        print(table.to_string(index=False))
    if args.csv:
        table.to_csv(args.csv, index=False)


if __name__ == "__main__":
    main()
