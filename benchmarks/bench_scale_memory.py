"""Peak memory of ``doe run`` against the run count: is it flat from 10⁴ to 10⁵ runs?

For each run count, an LHS of the shipped cable-lift study (nothing fitted, no
report: the campaign engine, the store and the tables) runs in a child process
(``doe run --no-report``), and the child's own peak resident memory is read from
``os.wait4`` (the kernel's ``ru_maxrss`` of that process alone). Printed per run
count: wall time, peak memory, the size of ``results.csv``; then the ratio of the
largest run count's peak to the smallest's, which is 1 for memory that does not
grow with the campaign (issue 29's target: at most 1 GiB, flat in the run count).

    python benchmarks/bench_scale_memory.py                    # 10000 and 100000 runs
    python benchmarks/bench_scale_memory.py --runs 1000 10000  # a quicker look
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("netns_cluster", ROOT / "tools" / "netns_cluster.py")
netns = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(netns)


def measure(runs: int, tmp: Path) -> dict:
    """Run an LHS of ``runs`` points in a child; its wall time [s], peak RSS [MiB] and table sizes."""
    study = netns.lhs_study(tmp, runs, f"lhs{runs}")
    out = tmp / f"out{runs}"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p))
    t = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "doe", "run", str(study), "--out", str(out), "--quiet",
                          "--no-report"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    err = p.stderr.read()
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0:
        raise SystemExit(f"doe run of {runs} runs failed ({p.returncode}): {err.decode()[-500:]}")
    table = out / "results.csv"
    with table.open("rb") as f:
        rows = sum(1 for _ in f) - 1
    return {"runs": runs, "wall": wall, "peak_mib": usage.ru_maxrss / 1024.0,  # ru_maxrss is in KiB on Linux
            "results_mib": table.stat().st_size / 2**20, "rows": rows}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, nargs="+", default=[10_000, 100_000])
    args = ap.parse_args()
    found = []
    with tempfile.TemporaryDirectory(prefix="hobm-scale-") as tmp:
        for n in sorted(args.runs):
            r = measure(n, Path(tmp))
            found.append(r)
            print(f"{r['runs']:>8} runs: {r['wall']:8.1f} s wall, peak RSS {r['peak_mib']:7.1f} MiB, "
                  f"results.csv {r['results_mib']:.1f} MiB ({r['rows']} rows)", flush=True)
    if len(found) > 1:
        lo, hi = found[0], found[-1]
        print(f"peak RSS at {hi['runs']} runs / at {lo['runs']} runs: {hi['peak_mib'] / lo['peak_mib']:.2f} "
              f"(flat: 1; target peak <= 1024 MiB: {'met' if hi['peak_mib'] <= 1024 else 'not met'})")


if __name__ == "__main__":
    main()
