"""Cost of the cable_lift_lwr model per simulated second, against the cable lift alone.

Both models simulate the same N runs (friction x mass x acceleration drawn over the
shipped study's ranges, its path and 3 s dwell) in this process, on the same threads:

1. ``CableLiftBackend.run_batch`` as ``doe run`` calls it (no traces): the baseline;
2. ``CableLiftLwrBackend.run_batch``: the same cable-lift runs (with their force
   traces) plus the LWR's joint path, torques and utilisations of every run.

The LWR's joint path is solved once per path geometry (inverse kinematics and
``mj_inverse`` at 1 mm knots, cached per process); its one-off cost is printed
apart, then both are timed warm (best of ``--repeat``). Target: the
ratio of costs per simulated second <= 1.5.

Usage: ``python benchmarks/bench_cable_lift_lwr.py [--runs 64] [--threads 2] [--repeat 3]``.
It prints the figures and the ratio; it asserts nothing.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sim_backend import cable_lift, cable_lift_lwr_method
from sim_backend.cable_lift import CableLiftBackend
from sim_backend.cable_lift_lwr import CableLiftLwrBackend

FIXED = {"start": [1.3, 1.2, 1.0], "end": [2.3, -0.6, 1.0], "cruise_speed": 2.0, "dwell": 3.0}


def _points(n: int) -> list[dict]:
    rng = np.random.default_rng(27)
    return [{"friction": float(f), "payload_mass": float(m), "acceleration": float(a)}
            for f, m, a in zip(rng.uniform(15, 45, n), rng.uniform(20, 40, n), rng.uniform(0.6, 2.0, n))]


def _best(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=64)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    points = _points(args.runs)
    simulated = sum(cable_lift.move_of(cable_lift.resolve({**FIXED, **p})).duration for p in points)

    cable, joined = CableLiftBackend(), CableLiftLwrBackend()
    cprep, jprep = cable.prepare(FIXED), None
    t0 = time.perf_counter()
    jprep = joined.prepare(FIXED)  # solves the joint path once (cached for the runs)
    path_once = time.perf_counter() - t0

    outs = joined.run_batch(jprep, points, args.threads)
    assert all(o.status == "done" for o in outs), [o.reason for o in outs if o.status != "done"][:1]
    t_cable = _best(lambda: cable.run_batch(cprep, points, args.threads), args.repeat)
    t_joined = _best(lambda: joined.run_batch(jprep, points, args.threads), args.repeat)

    print(f"{args.runs} runs, {simulated:.1f} s simulated, {args.threads} thread(s), best of {args.repeat}")
    print(f"  joint path, once per geometry ({cable_lift_lwr_method.KNOT_STEP * 1e3:g} mm knots): {path_once:.2f} s")
    print(f"  cable_lift_hobm alone:  {t_cable:.3f} s  = {t_cable / simulated * 1e3:.2f} ms per simulated second")
    print(f"  cable_lift_lwr:         {t_joined:.3f} s  = {t_joined / simulated * 1e3:.2f} ms per simulated second")
    print(f"  ratio (target <= 1.5):  {t_joined / t_cable:.2f}")
    print(f"  ratio with the joint path's one-off cost spread over these runs: "
          f"{(t_joined + path_once) / t_cable:.2f}")


if __name__ == "__main__":
    main()
