"""Refinement that scales (issue 29, item 3): a ``[refine]`` over many training runs against its simulation.

For each ``--runs N`` (default 1000; several values allowed) the shipped study
``studies/cable_lift_ccd.toml`` is rewritten with its ``[design]`` table
replaced by an N-run Latin hypercube, its ``[refine]`` table KEPT (so the
refinement fits its maximum of Gaussian processes to about N + the
validation runs + its budget), and ``python -m doe run STUDY --no-report`` runs
it in a fresh subprocess into a new temporary folder. Printed per run count:

* the wall time of the command (and its CPU time), ``simulation_seconds`` and every phase of the
  folder's ``timings.json`` (the ``refine`` phase especially);
* wall / ``simulation_seconds`` (issue 29's target: at most 2);
* the refinement's stop reason, its rounds and training runs (``refine.csv``),
  and its verification (``surrogate.json``'s ``verification``: the status and
  the largest relative error at the fresh points, from ``verify.csv``);
* how the headline GP components' hyperparameters were found
  (``statistics.hyperparameter_runs`` when fitted on a subset);
* the load average before and after (the machine may be shared).

With ``--memory N [N ...]`` it measures instead what the refinement's
Gaussian processes cost in memory at N training runs (the bound behind
``doe.study.MAX_GP_TRAINING``): in a fresh subprocess per N, the maximum of
three GP components (the shipped study's refined kind) on N synthetic runs of
three factors, fitted as refinement fits it (hyperparameters on the default
subset, then conditioned on every run), refitted with the hyperparameters kept
while the first fit is still held (as a round does), and asked for the mean and
standard deviation at 4,096 points (more than one chunk of its predictions); printed:
the peak resident memory above the process after its imports and data
(``ru_maxrss``), and that peak over 8 n^2 bytes (one n x n matrix).

Nothing is asserted.

Usage: ``python benchmarks/bench_refine_scale.py [--runs 1000 [2000 ...]] [--keep DIR] [--memory N ...]``.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "studies" / "cable_lift_ccd.toml"


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _load() -> str:
    return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def _row(what: str, value: str, note: str = "") -> None:
    print(f"  {what:<44s} {value:>14s}   {note}")


def refine_study(tmp: Path, runs: int) -> Path:
    """The shipped study with an LHS of ``runs`` points as its design, its ``[refine]`` kept."""
    out, skip = [], False
    for line in STUDY.read_text().splitlines():
        if line.startswith("["):
            skip = line.strip() == "[design]"
            if skip:
                out += ["[design]", 'type = "lhs"', f"runs = {runs}", ""]
        if not skip:
            out.append(line)
    text = "\n".join(out) + "\n"
    name = f"refine_scale_{runs}"
    path = tmp / f"{name}.toml"
    path.write_text(text.replace('name = "cable_lift_ccd"', f'name = "{name}"'))
    return path


def _csv(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _hyperparameter_runs(doc: dict) -> list:
    """Each GP component's ``statistics.hyperparameter_runs`` (None: optimised on every run)."""
    parts = doc.get("components") or [doc]
    return [((p.get("response") or {}).get("name"), (p.get("statistics") or {}).get("hyperparameter_runs"))
            for p in parts if p.get("kind") == "gp"]


def measure(tmp: Path, runs: int) -> None:
    study = refine_study(tmp, runs)
    out = tmp / f"run_{runs}"
    if out.exists():
        # a folder with stored runs would replay them: no simulation to compare the wall time with
        raise SystemExit(f"{out} exists: --keep needs a folder without a run_{runs} in it")
    before = _load()
    import resource

    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "doe", "run", str(study), "--out", str(out), "--no-report",
                           "--quiet"], env=_env(), cwd=ROOT, stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
    print(f"{runs}-run LHS with [refine] ({before} before)")
    _row("exit code", str(proc.returncode), proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "")
    timings = json.loads((out / "timings.json").read_text()) if (out / "timings.json").exists() else {}
    sim = timings.get("simulation_seconds", float("nan"))
    _row("wall", f"{wall:.1f} s", f"CPU {cpu:.1f} s (user + system, every thread); peak RSS "
                                   f"{cpu1.ru_maxrss / 1024:.0f} MiB (largest child so far)")
    _row("simulation_seconds", f"{sim:.1f} s")
    _row("wall / simulation_seconds", f"{wall / sim:.2f}", "(target <= 2)")
    for phase, sec in (timings.get("phases") or {}).items():
        _row(f"  phase {phase}", f"{sec:.1f} s", "<- refinement" if phase == "refine" else "")
    rounds = _csv(out / "refine.csv")
    if rounds:
        last = rounds[-1]
        _row("refinement rounds", str(len(rounds)),
             f"training runs {rounds[0]['training_runs']} -> {last['training_runs']}, "
             f"refine runs {last['refine_runs']}")
        _row("stop", last["stop"] or "?")
    doc = json.loads((out / "surrogate.json").read_text()) if (out / "surrogate.json").exists() else {}
    v = doc.get("verification") or {}
    fresh = _csv(out / "verify.csv")
    counted = [float(r["rel_error"]) for r in fresh if r.get("counted") == "True"]
    tol = float(v.get("tolerance", float("nan")))
    _row("verification", str(v.get("status")), f"draws {v.get('draws')}, tolerance {100 * tol:.3g} %")
    if counted:
        _row("largest error at the fresh points", f"{100 * max(counted):.3f} %",
             f"{len(counted)} of {len(fresh)} points with a limit inside the range")
    for name, n in _hyperparameter_runs(doc):
        _row(f"hyperparameters of {name}", "every run" if n is None else f"{n} runs")
    print(f"  {_load()} after")


_MEMORY = """
import resource, sys
import numpy as np, pandas as pd
import sklearn.gaussian_process  # noqa: F401 - imported before the baseline: its import is no GP's memory
import surrogate


n = int(sys.argv[1])
rng = np.random.default_rng(0)
X = rng.uniform(-1.0, 1.0, (n, 3))
data = pd.DataFrame(X, columns=["f", "m", "a"])
data["c1"] = 100 + 20 * np.sin(1.5 * X[:, 0]) + 15 * X[:, 2] + 5 * X[:, 1] * X[:, 2]
data["c2"] = 95 + 25 * X[:, 2] ** 2 + 10 * np.cos(X[:, 1])
data["c3"] = 90 + 8 * X[:, 0] + 12 * X[:, 1]
data["y"] = data[["c1", "c2", "c3"]].max(axis=1)
coding = {"f": (-1.0, 1.0), "m": (-1.0, 1.0), "a": (-1.0, 1.0)}
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
kw = dict(kind="maximum", components=["c1", "c2", "c3"], coding=coding)
rs = surrogate.fit(data, ["f", "m", "a"], "y", **kw)
again = surrogate.fit(data, ["f", "m", "a"], "y", **{**kw, **rs.refit_options(optimize=False)})
u = rng.uniform(-1.0, 1.0, (4096, 3))
again.predict_interval(f=u[:, 0], m=u[:, 1], a=u[:, 2])
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print((peak - base) * 1024)
"""


def memory(n: int, last: tuple | None) -> tuple:
    out = subprocess.run([sys.executable, "-c", _MEMORY, str(n)], env=_env(), cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout.split()
    peak = int(out[-1])
    # the growth since the previous run count, in n x n float64 matrices (what doe.study's bound counts)
    slope = ("" if last is None else
             f"; {(peak - last[1]) / (8 * (n * n - last[0] ** 2)):.1f} n x n matrices since {last[0]:,}")
    _row(f"{n:,} training runs: peak above imports", f"{peak / 2**20:.0f} MiB",
         f"{peak / (8 * n * n):.1f} x 8 n^2 bytes{slope}")
    return n, peak


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, nargs="+", default=[1000], help="LHS runs of the design")
    ap.add_argument("--keep", type=Path, default=None, help="keep the folders under this directory")
    ap.add_argument("--memory", type=int, nargs="+", default=None,
                    help="measure the refined GPs' peak memory at these training runs instead")
    args = ap.parse_args()
    if args.memory:
        print(f"{_load()}; the maximum of 3 GP components, 3 factors")
        last = None
        for n in args.memory:
            last = memory(n, last)
        return
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    print(f"{cores} cores, {_load()}")
    if args.keep:
        args.keep.mkdir(parents=True, exist_ok=True)
        for n in args.runs:
            measure(args.keep, n)
        return
    with tempfile.TemporaryDirectory(prefix="bench_refine_scale_") as tmp:
        for n in args.runs:
            measure(Path(tmp), n)


if __name__ == "__main__":
    main()
