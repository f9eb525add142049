"""A campaign across stand-in hosts: a Dask scheduler and two workers, each in its own network namespace.

The namespaces, their bridge and their 10.231.x.0/24 addresses are made by the test
and removed after it (``tools/netns_cluster.py``); the servers listen on those private
addresses only, which exist nowhere outside this machine's namespaces. Checked:

* the same LHS study gives a byte-identical ``results.csv`` on the cluster and on local
  threads (each run is a pure function of its point; the chunks may finish in any order);
* a worker host killed with SIGKILL mid-run is survived: the scheduler gives its tasks
  to the other worker, the command exits 0, and the results are the same, none lost or
  repeated.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed")

REPO = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("netns_cluster", REPO / "tools" / "netns_cluster.py")
netns = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(netns)

WHY = netns.available()
pytestmark = pytest.mark.skipif(WHY is not None, reason=f"no network namespaces here: {WHY}")

RUNS = 240


def _study(tmp: Path, name: str) -> Path:
    return netns.lhs_study(tmp, RUNS, name, dwell=1.0)


def _doe(*args, **kw):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p))
    return subprocess.Popen([sys.executable, "-m", "doe", *map(str, args)], env=env, cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def _stored(folder: Path) -> int:
    return netns.stored_runs(folder)


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("local")
    p = _doe("run", _study(tmp, "lhs_local"), "--out", tmp / "out", "--quiet", "--no-report", "--workers", "2")
    _, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    return (tmp / "out" / "results.csv").read_bytes()


def test_results_across_hosts_are_those_of_local_threads(local, tmp_path):
    with netns.NetnsCluster(workers=2) as cluster:
        assert cluster.address.startswith("tcp://10.231.")
        p = _doe("run", _study(tmp_path, "lhs_cluster"), "--out", tmp_path / "out", "--quiet", "--no-report",
                 "--executor", "dask", "--scheduler", cluster.address)
        _, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    assert (tmp_path / "out" / "results.csv").read_bytes() == local


def test_a_worker_host_killed_mid_run_is_survived_with_the_same_results(local, tmp_path):
    out = tmp_path / "out"
    with netns.NetnsCluster(workers=2) as cluster:
        p = _doe("run", _study(tmp_path, "lhs_kill"), "--out", out, "--quiet", "--no-report",
                 "--executor", "dask", "--scheduler", cluster.address)
        end = time.monotonic() + 120
        while _stored(out) == 0 and p.poll() is None and time.monotonic() < end:
            time.sleep(0.02)
        stored_at_kill = _stored(out)
        cluster.kill_worker(0)
        _, err = p.communicate(timeout=300)
    assert 0 < stored_at_kill < RUNS, stored_at_kill  # the host was lost mid-run
    assert p.returncode == 0, err
    assert (out / "results.csv").read_bytes() == local
    assert _stored(out) == RUNS  # every point once: nothing lost, nothing stored twice


def _dead_pid() -> int:
    """A process id no process can have: one above the kernel's largest."""
    return int(Path("/proc/sys/kernel/pid_max").read_text()) + 1


def test_a_network_left_by_a_killed_cluster_is_swept_and_a_live_ones_is_not():
    dead, live = f"hd{_dead_pid()}", f"hd{os.getpid()}"
    made = [f"{dead}s", f"{live}s"]
    for ns in made:
        subprocess.run(["ip", "netns", "add", ns], check=True, capture_output=True)
    subprocess.run(["ip", "link", "add", f"{dead}br", "type", "bridge"], check=True, capture_output=True)
    try:
        gone = netns.sweep_abandoned()
        listed = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout.split()
        links = subprocess.run(["ip", "-o", "link", "show"], capture_output=True, text=True).stdout
        assert set(gone) == {f"{dead}s", f"{dead}br"}
        assert f"{dead}s" not in listed and f"{live}s" in listed and f"{dead}br:" not in links
    finally:
        for ns in made:
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)
        subprocess.run(["ip", "link", "del", f"{dead}br"], capture_output=True)
