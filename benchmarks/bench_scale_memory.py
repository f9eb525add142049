"""Peak memory of ``doe run`` against the run count: is it flat from 10⁴ to 10⁵ runs?

For each run count, an LHS of the shipped cable-lift study (nothing fitted, no
report: the campaign engine, the store and the tables) runs in a child process
(``doe run --no-report``), and the child's own peak resident memory is read from
``os.wait4`` (the kernel's ``ru_maxrss`` of that process alone). Printed per run
count: wall time, peak memory, the size of ``results.csv``; then the ratio of the
largest run count's peak to the smallest's, which is 1 for memory that does not
grow with the campaign (issue 29's target: at most 1 GiB, flat in the run count).

With ``--kill-at F`` each run count is also run a second time into another
folder, killed with SIGKILL once its store holds ``F`` of the runs, and resumed
by the same command: printed are the runs stored at the kill, the runs the
resumed command simulated (the rest, none twice), its peak memory, and whether
its ``results.csv`` and ``design.csv`` are byte-identical to the uninterrupted
run's.

    python benchmarks/bench_scale_memory.py                    # 10000 and 100000 runs
    python benchmarks/bench_scale_memory.py --runs 1000 10000  # a quicker look
    python benchmarks/bench_scale_memory.py --runs 10000 100000 --kill-at 0.5
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("netns_cluster", ROOT / "tools" / "netns_cluster.py")
netns = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(netns)


def _child(study: Path, out: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p))
    return subprocess.Popen([sys.executable, "-m", "doe", "run", str(study), "--out", str(out), "--quiet",
                             "--no-report"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def _reap(p: subprocess.Popen) -> tuple[int, float, bytes]:
    """The child's exit code, its own peak RSS [MiB] (``ru_maxrss``, KiB on Linux) and its stderr."""
    err = p.stderr.read()
    _, status, usage = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    return p.returncode, usage.ru_maxrss / 1024.0, err


def measure(runs: int, tmp: Path) -> dict:
    """Run an LHS of ``runs`` points in a child; its wall time [s], peak RSS [MiB] and table sizes."""
    study = netns.lhs_study(tmp, runs, f"lhs{runs}")
    out = tmp / f"out{runs}"
    t = time.perf_counter()
    code, peak, err = _reap(_child(study, out))
    wall = time.perf_counter() - t
    if code != 0:
        raise SystemExit(f"doe run of {runs} runs failed ({code}): {err.decode()[-500:]}")
    table = out / "results.csv"
    with table.open("rb") as f:
        rows = sum(1 for _ in f) - 1
    return {"runs": runs, "wall": wall, "peak_mib": peak, "results_mib": table.stat().st_size / 2**20,
            "rows": rows, "study": study, "out": out}


def kill_and_resume(ref: dict, fraction: float, tmp: Path) -> dict:
    """The study of ``ref`` again into a new folder, SIGKILLed at ``fraction`` of its runs, then resumed."""
    runs, study = ref["runs"], ref["study"]
    out = tmp / f"killed{runs}"
    p = _child(study, out)
    while netns.stored_runs(out) < fraction * runs and p.poll() is None:
        time.sleep(0.05)
    if p.poll() is not None:
        raise SystemExit(f"the {runs}-run campaign finished before it could be killed")
    os.kill(p.pid, signal.SIGKILL)
    code, _, _ = _reap(p)
    at_kill = netns.stored_runs(out)
    t = time.perf_counter()
    code2, peak, err = _reap(_child(study, out))
    wall = time.perf_counter() - t
    if code2 != 0:
        raise SystemExit(f"the resumed {runs}-run campaign failed ({code2}): {err.decode()[-500:]}")
    with sqlite3.connect(f"file:{out / 'runs.sqlite'}?mode=ro", uri=True) as con:
        count, distinct = con.execute("SELECT COUNT(*), COUNT(DISTINCT key) FROM runs").fetchone()
    same = {name: (out / name).read_bytes() == (ref["out"] / name).read_bytes()
            for name in ("results.csv", "design.csv")}
    timings = json.loads((out / "timings.json").read_text())
    return {"killed_code": code, "at_kill": at_kill, "resumed_simulated": timings["runs_simulated"],
            "resume_wall": wall, "resume_peak_mib": peak, "stored": count, "distinct": distinct, "same": same}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, nargs="+", default=[10_000, 100_000])
    ap.add_argument("--kill-at", type=float, default=None, metavar="F",
                    help="also kill a second campaign (SIGKILL) once F of its runs are stored, resume it, compare")
    args = ap.parse_args()
    found = []
    with tempfile.TemporaryDirectory(prefix="hobm-scale-") as tmp:
        for n in sorted(args.runs):
            r = measure(n, Path(tmp))
            found.append(r)
            print(f"{r['runs']:>8} runs: {r['wall']:8.1f} s wall, peak RSS {r['peak_mib']:7.1f} MiB, "
                  f"results.csv {r['results_mib']:.1f} MiB ({r['rows']} rows)", flush=True)
            if args.kill_at is not None:
                k = kill_and_resume(r, args.kill_at, Path(tmp))
                print(f"{'':>8}       killed (exit {k['killed_code']}) with {k['at_kill']} runs stored; the rerun "
                      f"simulated {k['resumed_simulated']} in {k['resume_wall']:.1f} s (peak RSS "
                      f"{k['resume_peak_mib']:.1f} MiB); store {k['stored']} runs, {k['distinct']} distinct; "
                      + ", ".join(f"{n} {'byte-identical' if v else 'DIFFERENT'}" for n, v in k["same"].items()),
                      flush=True)
    if len(found) > 1:
        lo, hi = found[0], found[-1]
        print(f"peak RSS at {hi['runs']} runs / at {lo['runs']} runs: {hi['peak_mib'] / lo['peak_mib']:.2f} "
              f"(flat: 1; target peak <= 1024 MiB: {'met' if hi['peak_mib'] <= 1024 else 'not met'})")


if __name__ == "__main__":
    main()
