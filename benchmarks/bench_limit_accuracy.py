"""How close each refined headline gets to the simulator at fresh points, how safe it is, and at what cost.

For each case, ``doe run`` makes the headline ``surrogate.json`` as a user's
study would (design, validation, ``[refine]`` with its verification). Then, at
``--points`` fresh points of the other factors (a Latin hypercube seeded apart
from the study's own verification draws, so that neither refinement nor its
verification ever saw them), the simulator's own first crossing
(:func:`doe.limits.true_limits`, root tolerance ``doe.limits.XTOL`` of the range)
is the truth, and the benchmark prints:

- simulations the run used (every distinct run of its folder, checks and
  verification included);
- max and median relative error of the nominal limit at the fresh points
  (points where the simulator finds the whole range feasible count as right when
  the surrogate agrees, and as infinitely wrong when its answer is of another
  kind; a limit and "the whole range" are one answer read at the range's end,
  judged by their error, as the product's verification does);
- unsafe nominal limits and unsafe safe limits: beyond the simulator's limit by
  more than its root tolerance (this is the safe limit's measured coverage);
- the refinement's stopping reason and the headline's verification verdict;
- the simulations as a ratio of direct root-finding at the same points (the
  cost of answering those points without a surrogate);
- for the cable-lift CCD cases, the largest error on transects across the ridge
  where the mechanism switches (friction 15, 16.5 and 18 N·m, mass 26 to 28 kg
  in steps of 0.25 kg: where the limit falls from about 1.55 to 1.22 m/s² within
  a quarter kilogram): a band too narrow for 30 random points to land in often,
  which is what a smooth surrogate of the kinked maximum gets wrong.

Cases: the shipped CCD with ``[refine] kind`` = ``maximum`` (as shipped), ``gp``
and ``quadratic``; a Box–Behnken over the same factors at 100 N; the coupled
study (``side = "lower"``, motion time). ``--cases`` picks some of them.

Run: ``python benchmarks/bench_limit_accuracy.py [--points 30] [--cases ...] [--budget N]``
"""

from __future__ import annotations

import argparse
import re
import sqlite3
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parent.parent

#: stream of the evaluation points' generator (doe.refine_verify.fresh_points): the study's own
#: verification draws use streams 0, 1, 2
EVAL_STREAM = 0xBE1C4


def _refine_block(text: str, refine: str) -> str:
    """``text`` with its ``[refine]`` table's body replaced by ``refine``."""
    return re.sub(r"^\[refine\]\n.*?(?=^\[|\Z)", lambda m: "[refine]\n" + refine.strip() + "\n\n", text,
                  count=1, flags=re.M | re.S)


def _cable(kind: str | None, budget: int | None) -> str:
    text = (REPO / "studies" / "cable_lift_ccd.toml").read_text()
    if kind is None and budget is None:
        return text
    block = re.search(r"^\[refine\]\n(.*?)(?=^\[|\Z)", text, flags=re.M | re.S).group(1)
    lines = [ln for ln in block.splitlines() if not re.match(r"\s*(kind|budget|components)\s*=", ln)]
    if kind is not None:
        lines.append(f'kind = "{kind}"')
    if budget is not None:
        lines.append(f"budget = {budget}")
    return _refine_block(text, "\n".join(lines))


def _box_behnken() -> str:
    text = _cable(None, None)
    text = re.sub(r"^\[design\]\n.*?(?=^\[)", '[design]\ntype = "box-behnken"\ncenter = 1\n\n', text,
                  flags=re.M | re.S)
    return re.sub(r"^target = [0-9.]+", "target = 100.0", text, count=1, flags=re.M)


def _coupled() -> str:
    return (REPO / "studies" / "coupled_torques.toml").read_text()


def _runs(folder: Path) -> int:
    con = sqlite3.connect(folder / "runs.sqlite")
    try:
        return con.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    finally:
        con.close()


def _truth(plan, pts, folder: Path, workers: int | None):
    from doe.campaign.simulation import SimulationService
    from doe.execution import make_executor
    from doe.folder.store import ResultStore
    from doe.limits import true_limits

    exe = make_executor("local", plan.backend, plan.prepared, workers or 2, None)
    folder.mkdir(parents=True, exist_ok=True)
    try:
        with ResultStore(folder) as store:
            found = true_limits(plan, SimulationService.for_plan(plan, store, exe), pts)
    finally:
        exe.close()
    return found, _runs(folder)


#: the transects across the cable-lift CCD's ridge: (friction [N·m], mass [kg]) points
RIDGE = [{"friction": f, "mass": float(m)} for f in (15.0, 16.5, 18.0) for m in np.arange(26.0, 28.0001, 0.25)]


def _errors(rs, an, pts, found, tolerance):
    """Relative errors of ``rs``'s limit at ``pts`` against the simulator's (inf: another kind of answer)."""
    from doe.limits import surrogate_limits
    from doe.refine import answers_agree

    L = np.array([f["true_limit"] for f in found], float)
    Ls = [str(f["true_status"]) for f in found]
    counted = np.array([s == "inside" for s in Ls])
    v, st = surrogate_limits(rs, an, pts)
    # the product's own rule (doe.refine.answers_agree): a limit and the whole range agree when
    # they are within the tolerance at the range's end; a limit and none never do
    agree = answers_agree(st, v, Ls, L, tolerance)
    with np.errstate(invalid="ignore", divide="ignore"):
        err = np.where(counted, np.abs(v - L) / np.abs(L), 0.0)
    return np.where(agree, err, np.inf), v, L, counted


def _print_row(r: dict) -> None:
    ridge = "" if r.get("ridge") is None else f"{100 * r['ridge']:8.2f}%"
    print(f"{r['case']:30s} {r['sims']:5d} {100 * r['max']:7.2f}% {100 * r['median']:6.2f}% "
          f"{r['unsafe_nom']:3d}/{r['counted']:<2d} {r['unsafe_safe']:3d}/{r['counted']:<2d} "
          f"{100 * r['margin']:6.2f}% {r['stop']:>10s} {r['verdict']:>10s} "
          f"{r['sims'] / r['direct']:8.2f}x {r['wall']:8.1f} {ridge:>9s}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=30, help="fresh evaluation points per study")
    ap.add_argument("--cases", default="maximum,gp,quadratic,box_behnken,coupled",
                    help="comma-separated among maximum, gp, quadratic, box_behnken, coupled")
    ap.add_argument("--budget", type=int, default=None,
                    help="[refine] budget of the gp and quadratic cases (default: the shipped study's)")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--keep", default=None, help="folder for the runs (default: a new temporary one)")
    args = ap.parse_args()

    from doe.campaign.plan import prepare_design
    from doe.limits import XTOL
    from doe.pipeline import run_study
    from doe.refine_verify import fresh_points
    from surrogate import verification as ver

    cases = {
        "maximum": ("cable_lift_ccd", "CCD, maximum (shipped)", lambda: _cable(None, None)),
        "gp": ("cable_lift_ccd", "CCD, gp", lambda: _cable("gp", args.budget)),
        "quadratic": ("cable_lift_ccd", "CCD, quadratic", lambda: _cable("quadratic", args.budget)),
        "box_behnken": ("box_behnken_100N", "Box-Behnken at 100 N", _box_behnken),
        "coupled": ("coupled_torques", "coupled (lower, motion time)", _coupled),
    }
    chosen = [c.strip() for c in args.cases.split(",") if c.strip()]
    unknown = [c for c in chosen if c not in cases]
    if unknown:
        raise SystemExit(f"unknown case(s) {unknown}; choose among {', '.join(cases)}")
    tmp = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="bench_limit_accuracy."))
    tmp.mkdir(parents=True, exist_ok=True)

    print(f"limits at {args.points} fresh points per study that neither refinement nor its "
          "verification saw; truth: the simulator's first crossing")
    head = (f"{'case':30s} {'sims':>5s} {'max err':>8s} {'median':>7s} {'unsafe':>6s} {'unsafe':>6s} "
            f"{'margin':>7s} {'stop':>10s} {'verdict':>10s} {'vs direct':>9s} {'wall [s]':>8s} {'ridge':>9s}")
    print(head)
    print(f"{'':30s} {'':>5s} {'':>8s} {'':>7s} {'nominal':>6s} {'safe':>6s} {'':>7s} {'':>10s} {'':>10s} "
          f"{'':>9s} {'':>8s} {'max err':>9s}")
    truths: dict[str, tuple] = {}
    ridges: dict[str, list] = {}
    rows = []
    for name in chosen:
        family, label, text = cases[name]
        p = tmp / f"{name}.toml"
        p.write_text(text())
        plan = prepare_design(p)
        study, an = plan.study, plan.study.analysis
        solve = study.factor(an.solve)
        pts = fresh_points(study, args.points, stream=EVAL_STREAM)
        if family not in truths:
            t = time.perf_counter()
            found, n_direct = _truth(plan, pts, tmp / f"truth_{family}", args.workers)
            truths[family] = (found, n_direct, time.perf_counter() - t)
        found, n_direct, _ = truths[family]
        if family == "cable_lift_ccd" and family not in ridges:
            ridges[family] = _truth(plan, RIDGE, tmp / "truth_ridge", args.workers)[0]

        t = time.perf_counter()
        s = run_study(p, out=tmp / f"out_{name}", workers=args.workers)
        wall = time.perf_counter() - t
        rs = s.surrogate
        err, v, L, counted = _errors(rs, an, pts, found, study.refine.tolerance)
        ridge = (float(np.max(_errors(rs, an, RIDGE, ridges[family], study.refine.tolerance)[0]))
                 if family in ridges else None)
        record = rs.verification or {}
        margin = float(record.get("safe_margin", 0.0))
        safe = np.asarray(ver.safe_value(np.nan_to_num(v), margin, an.side), float)
        resolution = XTOL * (solve.high - solve.low) / np.abs(L)
        unsafe_nom = int(np.sum(counted & (ver.signed_errors(v, L, an.side) > resolution)))
        unsafe_safe = int(np.sum(counted & (ver.signed_errors(safe, L, an.side) > resolution)))
        rounds = pd.read_csv(tmp / f"out_{name}" / "refine.csv")
        rows.append(dict(case=label, sims=_runs(tmp / f"out_{name}"), direct=n_direct,
                         n=len(pts), counted=int(counted.sum()), max=float(np.max(err)),
                         median=float(np.median(err)), unsafe_nom=unsafe_nom, unsafe_safe=unsafe_safe,
                         stop=str(rounds["stop"].iloc[-1]), verdict=str(record.get("status", "none")),
                         margin=margin, wall=wall, ridge=ridge))
        _print_row(rows[-1])

    for fam, (_, n_direct, dt) in truths.items():
        print(f"direct root-finding, {fam}: {n_direct} simulations at {args.points} points ({dt:.1f} s)")
    print(f"(outputs in {tmp})")


if __name__ == "__main__":
    main()
