"""End-to-end speed of ``doe`` against the physics floor, measured in one run.

Each figure is the median of ``--repeat`` invocations in fresh subprocesses
(interpreter start-up included), printed next to the physics floor measured in
the same run on the same cores: a plain ``mujoco.rollout`` of exactly the runs
the command simulated (read back from its ``runs.sqlite``), best of three.

* ``doe --help``, against ``python -c pass``;
* whether ``import surrogate`` imports mujoco or matplotlib;
* a fresh ``doe run studies/cable_lift_ccd.toml`` into a new folder: wall time,
  ``simulation_seconds``, the wall time outside simulation, and wall / floor;
* the same command on the finished folder (nothing to simulate): wall time,
  and whether every table is byte-identical to the fresh run's;
* a ``--lhs N``-run (default 1000) LHS of the same study without its ``[refine]`` (the campaign engine, not the refinement's GP fits), end to end: wall /
  ``simulation_seconds`` and wall / floor;
* for both: a lower bound on the wall time outside simulation that no
  scheduling can beat on these cores: the interpreter starting and importing
  every module the run imported (measured in a fresh interpreter), plus the
  core-seconds of saving the report's figures as PNG (and SVG when the study
  asks; each figure built, then saved one after another in one process) divided
  by the cores.
  Simulation keeps every core busy, so those saves cannot hide behind it
  without slowing it by as much; the workspace maps, the fits, the
  refinement's arithmetic and the report's text are left out, so the true
  floor is higher;
* with ``--dask N`` (e.g. 10000): an N-run LHS simulated by a local Dask
  cluster (a scheduler and 2 one-thread workers on 127.0.0.1, started and
  stopped here) against local threads: simulate-phase throughput ratio, peak
  memory of the workers and the client, and whether the results are identical.

The machine may be shared: the load average (``os.getloadavg``) is printed
with the figures. Nothing is asserted.

Usage: ``python benchmarks/bench_end_to_end.py [--repeat 3] [--lhs 1000] [--dask 0]``.
"""

from __future__ import annotations

import argparse
import json
import os
import sqlite3
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "studies" / "cable_lift_ccd.toml"
TABLES = ("design.csv", "results.csv", "validation.csv", "limit_check.csv", "workspace/workspace.json")


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _wall(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=_env(), cwd=ROOT, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def _doe(*args) -> list[str]:
    return [sys.executable, "-m", "doe", *map(str, args)]


def _load() -> str:
    return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def _floor(folder: Path, threads: int) -> tuple[float, int]:
    """Seconds of a plain rollout of every run stored in ``folder/runs.sqlite``."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    sys.path.insert(0, str(ROOT))
    from bench_simulate import plain_rollout

    from sim_backend.cable_lift import CableLiftBackend
    from doe.study import load_study

    with sqlite3.connect(f"file:{folder / 'runs.sqlite'}?mode=ro", uri=True) as db:
        points = [json.loads(p) for (p,) in db.execute("SELECT params FROM runs WHERE status = 'done'")]
    backend = CableLiftBackend()
    prepared = backend.prepare(dict(load_study(STUDY).fixed))
    return plain_rollout(prepared, points, threads, repeat=3)


def _timings(folder: Path) -> dict:
    return json.loads((folder / "timings.json").read_text())


def _lhs_study(tmp: Path, runs: int, name: str, executor: str = "") -> Path:
    lines, out, skip = STUDY.read_text().splitlines(), [], False
    for line in lines:  # the [design] table replaced by an LHS of `runs` points
        if line.startswith("["):
            # the campaign engine is measured: no [refine] (bench_refine_scale.py measures a
            # refinement over such a design)
            skip = line.strip() in ("[design]", "[refine]")
            if line.strip() == "[design]":
                out += ["[design]", 'type = "lhs"', f"runs = {runs}", ""]
        if not skip:
            out.append(line)
    text = "\n".join(out) + "\n"
    text = text.replace('name = "cable_lift_ccd"', f'name = "{name}"')
    path = tmp / f"{name}.toml"
    path.write_text(text + executor)
    return path


_MODULES = """
import os, runpy, sys
sys.argv = ["doe", *sys.argv[2:]]
try:
    runpy.run_module("doe", run_name="__main__")
except SystemExit:
    pass
with open(os.environ["BENCH_MODULES_OUT"], "w") as f:
    f.write("\\n".join(sorted(m for m in sys.modules if m != "__main__" and not m.startswith("__"))))
"""

_IMPORT_ALL = """
import importlib, os, sys
os.environ.setdefault("MUJOCO_GL", "disable")  # as doe.cli.main sets it: the run's own imports, not more
for name in open(sys.argv[1]).read().split():
    try:
        importlib.import_module(name)
    except Exception:  # a module that only its parent can load (it was loaded with it)
        pass
"""

_FIGURE_SAVES = """
import sys, time
import doe.report._style as st

seconds, count = 0.0, 0
save = st.save
def timed(fig, folder, name, hooks=True, svg=False):
    global seconds, count
    t = time.process_time()
    try:
        return save(fig, folder, name, hooks, svg=svg)
    finally:
        seconds += time.process_time() - t
        count += 1
st.save = timed
from doe.report import build_report
build_report(sys.argv[1])
print(seconds, count)
"""


def _outside_floor(folder: Path, study: Path, tmp: Path, repeat: int) -> tuple[float, float, int]:
    """(start-up and imports of the run [s], core-seconds of its report's figure saves, figures).

    The modules are those a fresh ``doe run`` of ``study`` had loaded when it
    finished (it runs once more, into a scratch folder, to list them); the
    saves are timed (process CPU time) on a copy of ``folder`` with its
    figures removed, so that every figure is drawn.
    """
    import shutil

    listing = tmp / "modules.txt"
    subprocess.run([sys.executable, "-c", _MODULES, "doe", "run", str(study), "--out",
                    str(tmp / "modules_run"), "--quiet"], check=True, cwd=ROOT, stdout=subprocess.DEVNULL,
                   env={**_env(), "BENCH_MODULES_OUT": str(listing)})
    imports = statistics.median(_wall([sys.executable, "-c", _IMPORT_ALL, str(listing)]) for _ in range(repeat))
    copy = tmp / "figure_floor"
    shutil.rmtree(copy, ignore_errors=True)
    shutil.copytree(folder, copy)
    shutil.rmtree(copy / "figures", ignore_errors=True)
    (copy / "report.html").unlink(missing_ok=True)
    # every save in this process, one after another (HOBM_DOE_FIGURE_WORKERS=1: no forked savers,
    # whose saves this process could not time)
    out = subprocess.run([sys.executable, "-c", _FIGURE_SAVES, str(copy)], check=True, cwd=ROOT,
                         env={**_env(), "HOBM_DOE_FIGURE_WORKERS": "1"}, capture_output=True,
                         text=True).stdout.split()
    return imports, float(out[-2]), int(out[-1])


def _print_floor(folder: Path, study: Path, tmp: Path, repeat: int, cores: int, sim: float,
                 target_outside: float, target_label: str, wall: float) -> None:
    imports, saves, n = _outside_floor(folder, study, tmp, repeat)
    bound = imports + saves / cores
    _row("  floor outside simulation: start-up + imports", f"{imports:.3f} s")
    _row(f"  floor outside simulation: {n} figure saves", f"{saves:.3f} s", f"core-seconds, / {cores} cores")
    _row("  floor outside simulation (lower bound)", f"{bound:.3f} s",
         f"target {target_label}: {'reachable' if bound <= target_outside else 'NOT reachable on these cores'}")
    _row("  floor of the whole run (+ simulation_seconds)", f"{bound + sim:.3f} s",
         f"the run's wall: {wall / (bound + sim):.2f} x this floor (issue 29 item 1: target <= 1.25)")


def _row(what: str, value: str, ratio: str = "") -> None:
    print(f"  {what:<52s} {value:>12s}   {ratio}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--lhs", type=int, default=1000, help="runs of the large LHS (0: skip)")
    ap.add_argument("--dask", type=int, default=0, help="runs of the Dask LHS (0: skip)")
    args = ap.parse_args()
    threads = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    med = statistics.median
    print(f"{threads} cores, {_load()}, median of {args.repeat}")

    # -- start-up -------------------------------------------------------------------
    bare = med(_wall([sys.executable, "-c", "pass"]) for _ in range(args.repeat))
    helps = med(_wall(_doe("--help")) for _ in range(args.repeat))
    probe = subprocess.run([sys.executable, "-c", "import sys, surrogate; "
                            "print(sorted(m for m in ('mujoco', 'matplotlib') if m in sys.modules))"],
                           env=_env(), cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()
    print("start-up")
    _row("python -c pass", f"{bare:.3f} s")
    _row("doe --help", f"{helps:.3f} s", f"{helps / bare:.2f} x python start-up (target <= 0.3 s)")
    _row("import surrogate imports", probe or "[]", "(target [])")

    with tempfile.TemporaryDirectory(prefix="bench_e2e_") as tmp:
        tmp = Path(tmp)
        # -- fresh and rerun of the paper's study ----------------------------------------
        fresh, sims, outside = [], [], []
        for k in range(args.repeat):
            out = tmp / f"fresh{k}"
            fresh.append(_wall(_doe("run", STUDY, "--out", out, "--quiet")))
            t = _timings(out)
            sims.append(t["simulation_seconds"])
            outside.append(fresh[-1] - t["simulation_seconds"])
        out = tmp / "fresh0"
        tables = {f: (out / f).read_bytes() for f in TABLES if (out / f).exists()}
        reruns = [_wall(_doe("run", STUDY, "--out", out, "--quiet")) for _ in range(args.repeat)]
        same = all((out / f).read_bytes() == b for f, b in tables.items())
        floor, steps = _floor(out, threads)
        print(f"cable_lift_ccd ({steps} steps; physics floor = plain rollout of its runs: {floor:.3f} s)")
        _row("fresh doe run, wall", f"{med(fresh):.3f} s", f"{med(fresh) / floor:.2f} x floor (target <= 3 s)")
        _row("  simulation_seconds", f"{med(sims):.3f} s", f"{med(sims) / floor:.2f} x floor")
        _row("  wall outside simulation", f"{med(outside):.3f} s", "(target <= 1.5 s)")
        _print_floor(out, STUDY, tmp, args.repeat, threads, med(sims), 1.5, "<= 1.5 s outside, <= 3 s in all",
                     med(fresh))
        _row("rerun on the finished folder, wall", f"{med(reruns):.3f} s",
             f"{med(reruns) / floor:.2f} x floor (target <= 1 s); tables byte-identical: {same}")

        # -- a large LHS -----------------------------------------------------------------
        if args.lhs:
            study = _lhs_study(tmp, args.lhs, "lhs_big")
            out = tmp / "lhs"
            wall = _wall(_doe("run", study, "--out", out, "--quiet"))
            t = _timings(out)
            floor, steps = _floor(out, threads)
            print(f"{args.lhs}-run LHS ({steps} steps; physics floor {floor:.3f} s)")
            _row("fresh doe run, wall", f"{wall:.3f} s",
                 f"{wall / t['simulation_seconds']:.2f} x simulation_seconds (target <= 1.25); "
                 f"{wall / floor:.2f} x floor")
            _row("  simulation_seconds", f"{t['simulation_seconds']:.3f} s", f"{t['simulation_seconds'] / floor:.2f} x floor")
            for phase, sec in t["phases"].items():
                _row(f"  phase {phase}", f"{sec:.3f} s")
            sim = t["simulation_seconds"]
            _print_floor(out, study, tmp, args.repeat, threads, sim, 0.25 * sim, f"<= 0.25 x {sim:.2f} s", wall)

        # -- Dask --------------------------------------------------------------------------
        if args.dask:
            _dask(tmp, args.dask)
    print(_load())


def _dask(tmp: Path, runs: int) -> None:
    """An N-run LHS simulated by a local Dask cluster against local threads (simulate phase)."""
    from dask.distributed import LocalCluster

    local_study = _lhs_study(tmp, runs, "lhs_local")
    local = tmp / "dask_local"
    _wall(_doe("run", local_study, "--out", local, "--quiet"))
    t_local = _timings(local)["phases"]["simulate"]
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        study = _lhs_study(tmp, runs, "lhs_dask")
        out = tmp / "dask"
        cmd = ["/usr/bin/time", "-f", "%M"] + _doe("run", study, "--out", out, "--quiet", "--executor", "dask",
                                                      "--scheduler", cluster.scheduler_address)
        r = subprocess.run(cmd, env=_env(), cwd=ROOT, capture_output=True, text=True, check=True)
        client_kib = int(r.stderr.strip().splitlines()[-1])
        from dask.distributed import Client

        with Client(cluster) as c:
            peaks = c.run(lambda: __import__("resource").getrusage(__import__("resource").RUSAGE_SELF).ru_maxrss)
    t_dask = _timings(out)["phases"]["simulate"]
    same = (out / "results.csv").read_bytes() == (local / "results.csv").read_bytes()
    print(f"{runs}-run LHS on Dask (scheduler + 2 workers on 127.0.0.1) against local threads")
    _row("simulate phase, local threads", f"{t_local:.3f} s")
    _row("simulate phase, Dask", f"{t_dask:.3f} s", f"throughput {t_local / t_dask:.2f} x local (target >= 0.9)")
    _row("peak memory, doe client", f"{client_kib / 1024:.0f} MiB", "(target <= 1024 MiB)")
    _row("peak memory, each worker", ", ".join(f"{v / 1024:.0f}" for v in peaks.values()) + " MiB")
    _row("results.csv identical to local threads", str(same))


if __name__ == "__main__":
    main()
