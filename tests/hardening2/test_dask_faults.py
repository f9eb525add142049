"""Dask faults are one line each: a dead or wrong address within 5 s, a cluster lost mid-run with the
resume advice; the same command on a cluster again resumes to the same results."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from doe_cases import stored_runs
from fakebackend import DELAY_VARIABLE
from folder_checks import one_line

pytest.importorskip("distributed")

REPO = Path(__file__).resolve().parents[2]
DOE_TESTS = REPO / "tests" / "doe"
#: the doe command line with the fake model registered, in a fresh process
CLI = ("import sys; sys.path.insert(0, {tests!r});"
       "from sim_backend import registry; registry.BACKENDS['fake_hobm'] = 'fakebackend:FakeBackend';"
       "from doe.cli import main; sys.exit(main(sys.argv[1:]))")


def _env(**extra):
    return dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), str(DOE_TESTS), os.environ.get("PYTHONPATH", "")]),
                **extra)


def _doe(*args, timeout=120):
    return subprocess.run([sys.executable, "-c", CLI.format(tests=str(DOE_TESTS)), *map(str, args)],
                          env=_env(), capture_output=True, text=True, timeout=timeout)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("address, needle", [
    ("tcp://127.0.0.1:{port}", "cannot reach the Dask scheduler"),
    ("http://127.0.0.1:{port}", "is a web address"),
])
def test_a_dead_or_wrong_address_is_one_line_within_5_s_and_leaves_no_folder(write_study, tmp_path, address, needle):
    address = address.format(port=_free_port())
    t = time.monotonic()
    r = _doe("run", write_study(), "--out", tmp_path / "out", "--quiet", "--executor", "dask", "--scheduler", address)
    took = time.monotonic() - t
    assert r.returncode == 2
    line = one_line(r.stderr)
    assert needle in line and address in line, line
    assert "Exception ignored" not in r.stderr
    assert took < 5 + 3, took  # 5 s to the answer, and the interpreter's start and imports
    assert not (tmp_path / "out").exists()


def _start_cluster(port: int, tmp_path: Path, **env_extra):
    env = _env(**env_extra)
    sched = subprocess.Popen(["dask", "scheduler", "--port", str(port), "--no-dashboard"], env=env, cwd=tmp_path,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = subprocess.Popen(["dask", "worker", f"tcp://127.0.0.1:{port}", "--nthreads", "1", "--nworkers", "1",
                               "--no-dashboard"], env=env, cwd=tmp_path,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    import distributed

    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            with distributed.Client(f"tcp://127.0.0.1:{port}", timeout=2) as c:
                if c.nthreads():
                    return sched, worker
        except Exception:
            time.sleep(0.2)
    sched.kill(), worker.kill()
    pytest.skip("could not start a Dask cluster here")


def _stop(*procs):
    for p in procs:
        p.kill()
        p.wait()




def test_a_scheduler_lost_mid_run_is_one_line_and_the_same_command_resumes(write_study, tmp_path):
    study = write_study(replace=[("fit = false", "fit = false\n\n[execution]\nbatch_size = 1")])
    ref, out = tmp_path / "ref", tmp_path / "out"
    r = _doe("run", study, "--out", ref, "--quiet", "--no-report")
    assert r.returncode == 0, r.stderr
    port = _free_port()
    # the first cluster's worker is slowed, so that the scheduler dies mid-run; the reference
    # and the resumed run go at full speed, on the same study text
    sched, worker = _start_cluster(port, tmp_path, **{DELAY_VARIABLE: "0.15"})
    args = ["run", study, "--out", out, "--quiet", "--no-report", "--executor", "dask", "--scheduler", f"tcp://127.0.0.1:{port}"]
    proc = subprocess.Popen([sys.executable, "-c", CLI.format(tests=str(DOE_TESTS)), *map(str, args)], env=_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while stored_runs(out / "runs.sqlite") < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert proc.poll() is None, proc.stderr.read()
        sched.send_signal(signal.SIGKILL)
        err = proc.communicate(timeout=60)[1]
    finally:
        _stop(proc, sched, worker)
    assert proc.returncode == 2, err
    line = one_line(err)
    assert "the Dask cluster at" in line and "run the same command again" in line, line
    stored = stored_runs(out / "runs.sqlite")
    assert 3 <= stored < 20
    sched, worker = _start_cluster(port, tmp_path)
    try:
        r = _doe(*args)
    finally:
        _stop(sched, worker)
    assert r.returncode == 0, r.stderr
    assert (out / "results.csv").read_bytes() == (ref / "results.csv").read_bytes()
