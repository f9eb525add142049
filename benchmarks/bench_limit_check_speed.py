"""The simulator's limit check of the coupled study against the cable lift's, per simulated second.

Each shipped study's limit check (:func:`doe.limits.true_limits`: a scan of the solve
factor at every point of a grid of the other factors, then ``brentq``; every round of
all points simulated in one parallel ``ensure`` call) runs here as ``doe run`` runs it,
into a fresh result store, on the same executor and workers, after the study's design
runs as in ``doe run`` (so a model whose batches go to worker processes finds them
started; the design's own time, start-up included, is printed beside):

* ``studies/cable_lift_ccd.toml``: the 120 N acceleration limit over friction x mass;
* ``studies/coupled_torques.toml``: the lower limit of the motion time over mass x base
  offset.

Printed for each: points, simulations, simulated seconds (the runs' own durations:
the cable lift's move and dwell, the coupled move's motion time), wall time, and wall
time per simulated second; then the coupled check's cost per simulated second as a
ratio of the cable lift's (issue 23 item 6: "at the speed of the cable-lift check per
simulated second", i.e. a ratio <= 1). A second line counts the wall time per
simulation, which is what the two models' very different run lengths hide.

Usage: ``python benchmarks/bench_limit_check_speed.py [--grid 5] [--workers 2]``.
Nothing is asserted; the load average is printed with the figures.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _duration(model: str, params: dict) -> float:
    """A run's simulated duration [s]."""
    if model == "coupled_lwr":
        from sim_backend import coupled

        return float(coupled.resolve(params)["t_final"])
    from sim_backend import cable_lift

    return float(cable_lift.move_of(cable_lift.resolve(params)).duration)


def check(study: Path, grid: int, workers: int, folder: Path) -> dict:
    """Run the study's limit check on a ``grid`` x ``grid`` grid into a fresh store; its figures."""
    from doe.campaign.plan import prepare_design
    from doe.campaign.simulation import SimulationService
    from doe.design import points_for_model
    from doe.execution import make_executor
    from doe.folder.store import ResultStore
    from doe.grids import grid_points
    from doe.limits import true_limits

    plan = prepare_design(study)
    st, an = plan.study, plan.study.analysis
    others = [f for f in st.factors if f.name != an.solve]
    points = grid_points(others, [grid] * len(others))
    exe = make_executor("local", plan.backend, plan.prepared, workers, None)
    folder.mkdir(parents=True, exist_ok=True)
    try:
        with ResultStore(folder) as store:
            sim = SimulationService.for_plan(plan, store, exe)
            t0 = time.perf_counter()
            design_points = points_for_model(plan.natural, st.factors)
            sim.ensure(design_points, "design", keep=False)
            design = time.perf_counter() - t0
            design_runs, design_sim = sim.runs_simulated, sim.simulation_seconds
            t0 = time.perf_counter()
            found = true_limits(plan, sim, points)
            wall = time.perf_counter() - t0
            # the check's own simulations: a grid point's run the design already made costs it nothing
            keys = {k for f in found for k in f["keys"]} - set(sim.keys(design_points))
            runs = store.get_many(sorted(keys))
    finally:
        exe.close()
    fixed = dict(plan.prepared.fixed)
    simulated = sum(_duration(st.model, {**fixed, **r.params}) for r in runs.values())
    return {"points": len(points), "runs": sim.runs_simulated - design_runs, "simulated": simulated,
            "wall": wall, "sim_seconds": sim.simulation_seconds - design_sim, "design": design,
            "design_runs": design_runs,
            "inside": sum(f["true_status"] == "inside" for f in found)}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, default=5, help="levels of each other factor (grid x grid points)")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="bench_limit_check_speed."))
    rows = {}
    for name in ("cable_lift_ccd", "coupled_torques"):
        rows[name] = check(ROOT / "studies" / f"{name}.toml", args.grid, args.workers, tmp / name)
    print(f"limit check on a {args.grid} x {args.grid} grid, {args.workers} worker(s), "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"{'study':18s} {'points':>6s} {'inside':>6s} {'runs':>5s} {'simulated [s]':>13s} {'wall [s]':>8s} "
          f"{'in batches [s]':>14s} {'ms / sim. s':>11s} {'ms / run':>8s} {'design first [s]':>16s}")
    for name, r in rows.items():
        print(f"{name:18s} {r['points']:6d} {r['inside']:6d} {r['runs']:5d} {r['simulated']:13.1f} "
              f"{r['wall']:8.2f} {r['sim_seconds']:14.2f} {1e3 * r['wall'] / r['simulated']:11.2f} "
              f"{1e3 * r['wall'] / max(r['runs'], 1):8.2f} {r['design']:9.2f} ({r['design_runs']} runs)")
    c, k = rows["cable_lift_ccd"], rows["coupled_torques"]
    ratio = (k["wall"] / k["simulated"]) / (c["wall"] / c["simulated"])
    print(f"coupled / cable lift, wall per simulated second: {ratio:.2f} (target <= 1)")
    print(f"coupled / cable lift, wall per run: {(k['wall'] / k['runs']) / (c['wall'] / c['runs']):.2f}")
    print(f"(stores in {tmp})")


if __name__ == "__main__":
    main()
