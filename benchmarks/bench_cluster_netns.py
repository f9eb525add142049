"""A campaign across stand-in hosts against local threads: throughput per core, identical results, a host lost.

The hosts are network namespaces joined by a bridge (``tools/netns_cluster.py``): a
Dask scheduler in one, ``--workers`` one-process workers of ``--nthreads`` threads in
the others, talking over private 10.231.x.0/24 addresses as over a network. The same
``--runs``-point LHS of the shipped study (its model, path and conditions; nothing
fitted) runs three times, each into a fresh folder:

1. local threads (``--workers`` x ``--nthreads`` of them, the same cores);
2. on the cluster;
3. on the cluster again, one worker killed with SIGKILL once a tenth of the runs are stored.

Printed: the simulate phase of each (``timings.json``), the cluster's throughput per
core as a ratio of local threads' (issue 29 item 5: >= 0.9), whether both cluster
results.csv are byte-identical to local threads', and the stored run count after the
kill (every point once).

Needs root (network namespaces). Usage:
``python benchmarks/bench_cluster_netns.py [--runs 10000] [--workers 2] [--nthreads 1]``.
Nothing is asserted; the load average is printed with the figures.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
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


def _study(tmp: Path, runs: int, name: str) -> Path:
    return netns.lhs_study(tmp, runs, name)


def _doe(*args) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p))
    return subprocess.Popen([sys.executable, "-m", "doe", *map(str, args)], env=env, cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _finish(p: subprocess.Popen) -> None:
    _, err = p.communicate()
    if p.returncode != 0:
        raise SystemExit(f"doe run failed ({p.returncode}): {err.strip().splitlines()[-1:]}")


def _stored(folder: Path) -> int:
    return netns.stored_runs(folder)


def _simulate(folder: Path) -> float:
    return float(json.loads((folder / "timings.json").read_text())["phases"]["simulate"])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--nthreads", type=int, default=1)
    args = ap.parse_args(argv)
    why = netns.available()
    if why:
        raise SystemExit(f"bench_cluster_netns: {why}")
    tmp = Path(tempfile.mkdtemp(prefix="bench_cluster_netns."))
    cores = args.workers * args.nthreads

    _finish(_doe("run", _study(tmp, args.runs, "lhs_local"), "--out", tmp / "local", "--quiet",
                 "--workers", cores))
    with netns.NetnsCluster(args.workers, args.nthreads) as cluster:
        _finish(_doe("run", _study(tmp, args.runs, "lhs_cluster"), "--out", tmp / "cluster", "--quiet",
                     "--executor", "dask", "--scheduler", cluster.address))
    with netns.NetnsCluster(args.workers, args.nthreads) as cluster:
        out = tmp / "killed"
        p = _doe("run", _study(tmp, args.runs, "lhs_killed"), "--out", out, "--quiet",
                 "--executor", "dask", "--scheduler", cluster.address)
        while _stored(out) < args.runs // 10 and p.poll() is None:
            time.sleep(0.05)
        at_kill = _stored(out)
        cluster.kill_worker(0)
        t_kill = time.perf_counter()
        _finish(p)
        after_kill = time.perf_counter() - t_kill

    local, on_cluster, killed = (_simulate(tmp / n) for n in ("local", "cluster", "killed"))
    ref = (tmp / "local" / "results.csv").read_bytes()
    print(f"{args.runs}-run LHS, {args.workers} worker host(s) x {args.nthreads} thread(s) = {cores} core(s); "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"  simulate phase, local threads ({cores}):   {local:8.2f} s")
    print(f"  simulate phase, across namespaces:      {on_cluster:8.2f} s   throughput per core "
          f"{local / on_cluster:.2f} x local (target >= 0.9)")
    print(f"  results.csv identical to local threads: {(tmp / 'cluster' / 'results.csv').read_bytes() == ref}")
    print(f"  one worker killed at {at_kill} stored runs: simulate phase {killed:.2f} s "
          f"({after_kill:.1f} s after the kill), exit 0, results.csv identical: "
          f"{(out / 'results.csv').read_bytes() == ref}, stored runs {_stored(out)} of {args.runs}")
    print(f"(folders in {tmp})")


if __name__ == "__main__":
    main()
