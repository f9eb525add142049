"""A Dask cluster across stand-in hosts: a scheduler and workers, each in its own network namespace.

Each stand-in host is a Linux network namespace (``ip netns``) joined to a bridge in
the caller's namespace by a veth pair, with an address of a private /24 that exists
only between the namespaces this module makes: the scheduler and every worker talk
to each other, and the client (the caller, e.g. ``doe run --executor dask``) to them,
over that bridge exactly as over a network, and nothing outside the machine can see
them. Everything made is removed on exit, also after an error.

Needs root (or CAP_NET_ADMIN and CAP_SYS_ADMIN) and iproute2's ``ip``; :func:`available`
says whether this machine can.

    with NetnsCluster(workers=2) as cluster:
        subprocess.run(["doe", "run", study, "--executor", "dask", "--scheduler", cluster.address])
        cluster.kill_worker(0)   # a host lost mid-run

Run as a script it starts a cluster and waits (Ctrl-C stops it):
``python tools/netns_cluster.py [--workers 2] [--nthreads 1]``.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PORT = 8786


def lhs_study(folder: Path, runs: int, name: str, dwell: float | None = None) -> Path:
    """The shipped study's model, path and conditions with an LHS of ``runs`` points, nothing fitted.

    What the cluster's test and benchmark run: the campaign engine and the executor, not
    the refinement (``[design]`` an LHS, no ``[refine]``, ``[analysis] fit = false``).
    """
    out, skip = [], False
    for line in (ROOT / "studies" / "cable_lift_ccd.toml").read_text().splitlines():
        if line.startswith("["):
            skip = line.strip() in ("[design]", "[refine]", "[analysis]")
            if line.strip() == "[design]":
                out += ["[design]", 'type = "lhs"', f"runs = {runs}", ""]
            if line.strip() == "[analysis]":
                out += ["[analysis]", "fit = false", ""]
        if not skip:
            out.append(line)
    text = "\n".join(out).replace('name = "cable_lift_ccd"', f'name = "{name}"')
    if dwell is not None:
        text = text.replace("dwell = 3.0", f"dwell = {dwell}")
    path = Path(folder) / f"{name}.toml"
    path.write_text(text + "\n")
    return path


def stored_runs(folder: Path) -> int:
    """Runs in ``folder``'s result store so far (0 before it exists), read without locking it."""
    import sqlite3

    try:
        con = sqlite3.connect(f"file:{Path(folder) / 'runs.sqlite'}?mode=ro", uri=True, timeout=0.2)
        try:
            return con.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
        finally:
            con.close()
    except sqlite3.Error:
        return 0


def available() -> str | None:
    """None when network namespaces can be made here, else why not (one line)."""
    if shutil.which("ip") is None:
        return "iproute2's ip is not installed"
    if os.geteuid() != 0:
        return "making network namespaces needs root"
    name = f"hdprobe{os.getpid() % 100000}"
    r = subprocess.run(["ip", "netns", "add", name], capture_output=True, text=True)
    if r.returncode != 0:
        return f"ip netns add failed: {r.stderr.strip()}"
    subprocess.run(["ip", "netns", "del", name], capture_output=True)
    return None


def _ip(*args: str, ns: str | None = None) -> None:
    cmd = (["ip", "netns", "exec", ns, "ip"] if ns else ["ip"]) + list(args)
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: {r.stderr.strip()}")


_ABANDONED = re.compile(r"hd(\d+)(?:s|w\d+|br|v\d+a)")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def sweep_abandoned() -> list[str]:
    """Remove the namespaces, links and processes a killed cluster left behind; their names.

    A cluster's names carry its creator's process id (``hd<pid>``); a creator
    killed with SIGKILL (a test run stopped by a timeout) never tears its network
    down, and its scheduler and workers go on running inside the namespaces.
    """
    gone = []
    listed = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout.split()
    for ns in listed:
        m = _ABANDONED.fullmatch(ns)
        if m is None or _alive(int(m.group(1))):
            continue
        pids = subprocess.run(["ip", "netns", "pids", ns], capture_output=True, text=True).stdout.split()
        for pid in pids:
            try:
                os.kill(int(pid), signal.SIGKILL)
            except (ProcessLookupError, ValueError):
                pass
        subprocess.run(["ip", "netns", "del", ns], capture_output=True)
        gone.append(ns)
    links = subprocess.run(["ip", "-o", "link", "show"], capture_output=True, text=True).stdout
    for name in re.findall(r"^\d+: ([^:@\s]+)", links, flags=re.M):
        m = _ABANDONED.fullmatch(name)
        if m is not None and not _alive(int(m.group(1))):
            subprocess.run(["ip", "link", "del", name], capture_output=True)
            gone.append(name)
    return gone


class NetnsCluster:
    """A scheduler and ``workers`` Dask workers, each in a network namespace of its own.

    Parameters
    ----------
    workers : int
        Worker hosts (each one worker process, no nanny: killing it loses the host).
    nthreads : int
        Threads of each worker.
    subnet : int
        The third octet of the private 10.231.x.0/24 (default from the process id).
    env : dict, optional
        Environment of the scheduler and workers (default: this one, with the
        repository on ``PYTHONPATH`` so that they import its models).

    Attributes
    ----------
    address : str
        The scheduler's address, ``tcp://10.231.x.10:8786``.
    hosts : list of str
        The namespaces: the scheduler's, then each worker's.
    """

    def __init__(self, workers: int = 2, nthreads: int = 1, subnet: int | None = None,
                 env: dict | None = None):
        self.n, self.nthreads = workers, nthreads
        self.tag = f"hd{os.getpid()}"  # the creator's whole id: sweep_abandoned tells a dead one by it
        self.subnet = subnet if subnet is not None else 20 + os.getpid() % 200
        self.bridge = f"{self.tag}br"
        self.hosts = [f"{self.tag}s"] + [f"{self.tag}w{i}" for i in range(workers)]
        self.ips = [f"10.231.{self.subnet}.{10 + i}" for i in range(len(self.hosts))]
        self.address = f"tcp://{self.ips[0]}:{PORT}"
        self.env = dict(env) if env is not None else dict(
            os.environ, PYTHONPATH=os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p))
        self.procs: list[subprocess.Popen] = []
        self._made: list[tuple[str, str]] = []

    # -- the network ----------------------------------------------------------------
    def _network(self) -> None:
        sweep_abandoned()
        _ip("link", "add", self.bridge, "type", "bridge")
        self._made.append(("link", self.bridge))
        _ip("addr", "add", f"10.231.{self.subnet}.1/24", "dev", self.bridge)
        _ip("link", "set", self.bridge, "up")
        for k, (ns, addr) in enumerate(zip(self.hosts, self.ips)):
            subprocess.run(["ip", "netns", "add", ns], check=True, capture_output=True)
            self._made.append(("netns", ns))
            outer, inner = f"{self.tag}v{k}a", f"{self.tag}v{k}b"
            _ip("link", "add", outer, "type", "veth", "peer", "name", inner)
            self._made.append(("link", outer))
            _ip("link", "set", inner, "netns", ns)
            _ip("link", "set", outer, "master", self.bridge)
            _ip("link", "set", outer, "up")
            _ip("addr", "add", f"{addr}/24", "dev", inner, ns=ns)
            _ip("link", "set", inner, "up", ns=ns)
            _ip("link", "set", "lo", "up", ns=ns)

    def _teardown_network(self) -> None:
        for kind, name in reversed(self._made):
            if kind == "netns":
                subprocess.run(["ip", "netns", "del", name], capture_output=True)
            else:
                subprocess.run(["ip", "link", "del", name], capture_output=True)
        self._made.clear()

    # -- the processes ----------------------------------------------------------------
    def _start(self, ns: str, args: list[str]) -> subprocess.Popen:
        p = subprocess.Popen(["ip", "netns", "exec", ns, sys.executable, "-m", "dask", *args], env=self.env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        self.procs.append(p)
        return p

    def _wait_for_scheduler(self, timeout: float) -> None:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            try:
                socket.create_connection((self.ips[0], PORT), timeout=0.5).close()
                return
            except OSError:
                time.sleep(0.1)
        raise RuntimeError(f"the scheduler at {self.address} did not start within {timeout:g} s")

    def wait_for_workers(self, n: int | None = None, timeout: float = 60.0) -> None:
        """Block until ``n`` workers (default all) are connected to the scheduler."""
        from distributed import Client

        with Client(self.address, timeout=timeout, set_as_default=False) as c:
            c.wait_for_workers(self.n if n is None else n, timeout=timeout)

    def __enter__(self) -> "NetnsCluster":
        try:
            self._network()
            self._start(self.hosts[0], ["scheduler", "--host", self.ips[0], "--port", str(PORT),
                                        "--no-dashboard", "--no-show"])
            self._wait_for_scheduler(30.0)
            for ns, addr in zip(self.hosts[1:], self.ips[1:]):
                self._start(ns, ["worker", self.address, "--host", addr, "--nthreads", str(self.nthreads),
                                 "--no-nanny", "--no-dashboard", "--memory-limit", "0"])
            self.wait_for_workers()
        except BaseException:
            self.close()
            raise
        return self

    def kill_worker(self, i: int) -> None:
        """SIGKILL worker ``i``'s process: the host is lost without a word to the scheduler."""
        p = self.procs[1 + i]
        os.killpg(p.pid, signal.SIGKILL)
        p.wait(timeout=10)

    def close(self) -> None:
        for p in reversed(self.procs):
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGTERM)
                    p.wait(timeout=5)
                except (ProcessLookupError, subprocess.TimeoutExpired):
                    try:
                        os.killpg(p.pid, signal.SIGKILL)
                    except ProcessLookupError:
                        pass
                    p.wait(timeout=5)
        self.procs.clear()
        self._teardown_network()

    def __exit__(self, *exc) -> None:
        self.close()


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--nthreads", type=int, default=1)
    args = ap.parse_args(argv)
    why = available()
    if why:
        raise SystemExit(f"netns_cluster: {why}")
    with NetnsCluster(args.workers, args.nthreads) as cluster:
        print(f"scheduler {cluster.address}; workers in {', '.join(cluster.hosts[1:])}; Ctrl-C stops", flush=True)
        try:
            while True:
                time.sleep(1)
        except KeyboardInterrupt:
            pass


if __name__ == "__main__":
    main()
