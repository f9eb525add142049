"""How close each way of answering the limit question gets to the simulator, and at what cost.

On ``studies/cable_lift_ccd.toml`` (the 120 N acceleration limit over friction
15-45 N*m and payload mass 20-40 kg), compared over a 7 x 7 (friction, mass)
grid none of them trained on:

- the paper's quadratic on the CCD (``doe run`` without ``[refine]``: design,
  validation and the 5 x 5 limit checks);
- each surrogate kind with and without refinement (``[refine]`` with
  ``budget = 0``: the kind fitted to the design and validation runs and
  checked on the grid; then with the study's refinement budget);
- the baseline: direct first-crossing root-finding on the simulator at every
  point of the 7 x 7 grid (``doe.limits.true_limits``), which is also the
  truth the others are measured against.

Printed for each: simulations used (every distinct run of its folder, checks
included), max and median relative limit error on the 7 x 7 grid, unsafe
errors (a limit above the simulator's by more than the 1 % tolerance), and
the simulations as a ratio of the baseline's. Target: max error <= 1 % with
fewer simulations than the baseline.

The Gaussian-process kind is ``surrogate``'s ``gp`` kind (scikit-learn,
Matérn 5/2, ARD), fitted through ``surrogate.fit(..., kind="gp")``; the
``maximum`` kind fits one such GP to each phase peak the model declares
``peak_effort`` the largest of (the shipped study's default ``[refine]`` kind).

Run: ``python benchmarks/bench_limit_accuracy.py [--budget N] [--batch N]``
"""

from __future__ import annotations

import argparse
import re
import sqlite3
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))

TOL = 0.01


def _study_text(refine: str | None) -> str:
    text = (REPO / "studies" / "cable_lift_ccd.toml").read_text()
    text = re.split(r"^\[refine\]", text, flags=re.M)[0].rstrip() + "\n"
    return text + (f"\n[refine]\n{refine}\n" if refine is not None else "")


def _runs(folder: Path) -> int:
    con = sqlite3.connect(folder / "runs.sqlite")
    try:
        return con.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    finally:
        con.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=int, default=160, help="[refine] budget (the shipped study's: 160)")
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--tolerance", type=float, default=TOL,
                    help="[refine] tolerance (the 7 x 7 grid is always judged at 1 %%)")
    ap.add_argument("--kinds", default="quadratic,gp,maximum",
                    help="kinds to compare (comma-separated; maximum = the largest of GPs of the "
                         "phase peaks the model declares peak_effort the maximum of)")
    ap.add_argument("--truth", default=None,
                    help="folder of a store to keep the baseline's runs in (reused when it holds "
                         "them: the baseline's simulations are then read, not run again)")
    args = ap.parse_args()

    from doe.limits import surrogate_limits, true_limits
    from doe.campaign.plan import prepare_design
    from doe.campaign.simulation import SimulationService
    from doe.execution import make_executor
    from doe.folder.store import ResultStore
    from doe.grids import grid_points
    from doe.pipeline import run_study
    from doe.refine import relative_errors
    from surrogate import KINDS

    kinds = args.kinds.split(",")
    missing = [k for k in kinds if k not in KINDS]
    if missing:
        raise SystemExit(f"unknown surrogate kind(s) {missing}; available: {tuple(KINDS)}")

    tmp = Path(tempfile.mkdtemp(prefix="bench_limit_accuracy."))
    base_toml = tmp / "paper.toml"
    base_toml.write_text(_study_text(None))
    plan = prepare_design(base_toml)
    study, an = plan.study, plan.study.analysis
    others = [f for f in study.factors if f.name != an.solve]
    grid7 = list(grid_points(others, 7))

    # -- baseline: first-crossing root-finding on the simulator at every 7 x 7 point
    t0 = time.perf_counter()
    exe = make_executor("local", plan.backend, plan.prepared, args.workers or 2, None)
    truth_dir = Path(args.truth) if args.truth else tmp / "truth"
    truth_dir.mkdir(parents=True, exist_ok=True)
    try:
        with ResultStore(truth_dir) as store:
            truth = true_limits(plan, SimulationService.for_plan(plan, store, exe), grid7)
    finally:
        exe.close()
    L = np.array([t["true_limit"] for t in truth])
    n_base = _runs(truth_dir)
    t_base = time.perf_counter() - t0

    rows = [("direct root-finding (baseline)", n_base, 0.0, 0.0, 0, t_base)]

    def measure(label, refine_table):
        p = tmp / f"{len(rows)}.toml"
        p.write_text(_study_text(refine_table))
        out = tmp / f"out{len(rows)}"
        t = time.perf_counter()
        s = run_study(p, out=out, workers=args.workers)
        dt = time.perf_counter() - t
        v, _ = surrogate_limits(s.surrogate, an, grid7)
        err = relative_errors(v, L)
        unsafe = int(np.sum((v - L) / np.abs(L) > TOL))
        rows.append((label, _runs(out), float(np.max(err)), float(np.median(err)), unsafe, dt))

    measure("paper: quadratic on the CCD", None)
    for kind in kinds:
        name = kind
        measure(f"{name}, no refinement", f'kind = "{kind}"\nbudget = 0')
        measure(f"{name}, refined", f'kind = "{kind}"\nbudget = {args.budget}\nbatch = {args.batch}'
                                     f"\ntolerance = {args.tolerance}")

    print(f"cable_lift_ccd: {an.solve} limit for {an.target:g} N over a 7 x 7 "
          f"({', '.join(f.name for f in others)}) grid none of the methods trained on")
    print(f"{'method':42s} {'simulations':>11s} {'max err':>8s} {'median':>8s} {'unsafe':>6s} "
          f"{'vs baseline':>11s} {'wall [s]':>8s}")
    for label, n, mx, md, unsafe, dt in rows:
        print(f"{label:42s} {n:11d} {100 * mx:7.2f}% {100 * md:7.2f}% {unsafe:6d} "
              f"{n / n_base:10.2f}x {dt:8.1f}")
    best = [r for r in rows[1:] if r[2] <= TOL]
    if best:
        b = min(best, key=lambda r: r[1])
        print(f"target (max error <= 1 % with fewer simulations than the baseline): "
              f"{'met' if b[1] < n_base else 'NOT met'} by '{b[0]}': {b[1]} vs {n_base} "
              f"simulations ({b[1] / n_base:.2f}x)")
    else:
        print("target (max error <= 1 % with fewer simulations than the baseline): NOT met")
    print(f"(outputs in {tmp})")


if __name__ == "__main__":
    main()
