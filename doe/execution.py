"""Where simulations run: local threads, or an existing Dask cluster.

Both executors take chunks of points and yield ``(chunk index, outcomes)`` as
chunks finish; the simulation service (:mod:`doe.campaign.simulation`) commits each chunk to
the store as it arrives.
The executor is what runs the work; the simulation model (a
:class:`sim_backend.model.Model`) is what is run. Because a model's results
depend only on the point and the prepared model (see :mod:`sim_backend.model`),
the chunking, the thread count and the order in which chunks finish never
change a number. ``[execution] executor`` (also accepted as ``backend``) and
``doe run --executor`` (also accepted as ``--backend``) choose one:

* :class:`LocalExecutor` hands each chunk to ``model.run_batch`` with
  ``nthread = workers`` (MuJoCo's batched rollout threads do the parallel work).
* :class:`DaskExecutor` submits one task per chunk to a ``dask.distributed``
  scheduler, each task running ``run_batch`` with ``nthread = 1`` (the cluster's
  worker threads do the parallel work), and gathers tasks as they complete.
"""

from __future__ import annotations

import contextlib
import math
import os
import traceback
from typing import TYPE_CHECKING, Any, Iterator, Mapping, Protocol, Sequence, runtime_checkable

from doe.errors import HobmError
from doe.registry import Registry

if TYPE_CHECKING:  # imported where needed: the CLI's --help reads EXECUTORS without numpy
    from sim_backend.backend import RunOutcome

#: environment variables that set the thread count of the BLAS and OpenMP libraries NumPy, SciPy
#: and scikit-learn load (OpenBLAS, MKL, OpenMP), read when each library loads
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")


#: environment variable: how many processes save the report's figures (default one per core the
#: process may run on; 1 saves them in the drawing process itself)
FIGURE_WORKERS_VARIABLE = "HOBM_DOE_FIGURE_WORKERS"


def cores() -> int:
    """Cores this process may run on (its affinity mask on Linux)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def figure_workers() -> int:
    """Processes that save the report's figures: ``$HOBM_DOE_FIGURE_WORKERS``, else one per core.

    One process saves in the process that draws, with no pickling and no fork:
    what a caller already running one job per core (a test suite, a batch of
    studies) wants, where a pool in each job would contend for the same cores.
    The figures are the same bytes for any count.

    Raises
    ------
    HobmError
        If the variable is set to anything but a whole number >= 1.
    """
    raw = os.environ.get(FIGURE_WORKERS_VARIABLE, "").strip()
    if not raw:
        return cores()
    if raw.isascii() and raw.isdigit() and int(raw) >= 1:
        return int(raw)
    raise HobmError(f"environment variable {FIGURE_WORKERS_VARIABLE}: expected a whole number >= 1 "
                    f"(processes saving the report's figures), got {raw!r}")


@contextlib.contextmanager
def one_blas_thread():
    """Run the block with one thread in every BLAS library NumPy and SciPy have loaded.

    The matrices a campaign factors and multiplies (a fit's design matrix, a
    Gaussian process's kernel over at most a few thousand runs) are too small for
    threads to pay: a threaded BLAS spins its threads on cores the simulations, a
    second process or another test worker are using, and a Gaussian-process fit is
    slower on threads than on one, idle or busy (benchmarks/bench_blas_threads.py,
    figures in benchmarks/README.md). One thread
    also makes the numbers independent of the machine's core count: the threaded
    triangular solves round differently (in the last bits of a posterior standard
    deviation). The simulations do not use BLAS; MuJoCo's own threads are untouched.
    """
    import numpy  # noqa: F401  (its BLAS)
    import scipy.linalg  # noqa: F401  (SciPy's own BLAS, which the fits and GP posteriors call)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


#: where the work runs (``[execution] executor``, ``doe run --executor``): name -> executor class
EXECUTORS = Registry("executor", {
    "local": "doe.execution:LocalExecutor",
    "dask": "doe.execution:DaskExecutor",
}, HobmError)


@runtime_checkable
class Executor(Protocol):
    """What runs a campaign's simulations (what :class:`doe.campaign.simulation.SimulationService` uses).

    Attributes
    ----------
    name : str
        The executor's name (``timings.json``'s ``executor``).
    workers : int
        Simulations it runs at once (``timings.json``'s ``workers``).
    """

    name: str
    workers: int

    @classmethod
    def from_options(cls, model, prepared: Any, workers: int, scheduler: str | None) -> "Executor":
        """The executor for a study, from the options it reads (``--workers``, ``--scheduler``)."""

    def default_batch_size(self, n_runs: int) -> int:
        """Runs per committed chunk when ``[execution] batch_size`` is not set."""

    def map(self, chunks: Sequence[Sequence[Mapping[str, float]]], traces: bool = False
            ) -> Iterator[tuple[int, list[RunOutcome]]]:
        """Yield ``(chunk index, outcomes)`` as chunks finish (any order); ``traces`` asks for traces."""

    def close(self) -> None:
        """Release what the executor holds (threads, a cluster connection)."""


def run_chunk(model, prepared: Any, points: Sequence[Mapping[str, float]], nthread: int,
              traces: bool) -> list[RunOutcome]:
    """``model.run_batch`` that never raises: a crash fails runs, not the campaign.

    The protocol asks models to report failures as outcomes; should one raise
    anyway, the chunk is retried point by point so that only the points that
    raise are recorded as failed, with the exception as their reason.
    """
    try:
        outcomes = model.run_batch(prepared, list(points), nthread=nthread, traces=traces)
        if len(outcomes) != len(points):
            raise RuntimeError(f"run_batch returned {len(outcomes)} outcomes for {len(points)} points")
        return outcomes
    except MemoryError:
        raise  # the machine's state, not the runs' result: the campaign stops, nothing is stored
    except Exception:
        if len(points) == 1:
            exc_line = traceback.format_exc().strip().splitlines()[-1]
            nan = {r: math.nan for r in model.responses}
            from sim_backend.backend import RunOutcome

            return [RunOutcome("failed", nan, f"backend raised {exc_line}", 0)]
    return [run_chunk(model, prepared, [p], nthread, traces)[0] for p in points]


class LocalExecutor:
    """Run chunks one after another in this process, ``workers`` threads each.

    Parameters
    ----------
    model : sim_backend.model.Model
        The simulation model.
    prepared : object
        ``model.prepare(study.fixed)``.
    workers : int
        Threads given to ``run_batch``.
    """

    name = "local"

    def __init__(self, model, prepared: Any, workers: int):
        self.model, self.prepared, self.workers = model, prepared, workers

    @classmethod
    def from_options(cls, model, prepared: Any, workers: int, scheduler: str | None) -> "LocalExecutor":
        """``workers`` threads (a scheduler is not used)."""
        return cls(model, prepared, workers)

    def default_batch_size(self, n_runs: int) -> int:
        """Runs per chunk: large enough to keep every thread busy, small enough to commit often."""
        return max(1, min(n_runs, 32 * self.workers))

    def map(self, chunks: Sequence[Sequence[Mapping[str, float]]], traces: bool = False
            ) -> Iterator[tuple[int, list[RunOutcome]]]:
        """Yield ``(index, outcomes)`` for each chunk, in order."""
        for i, chunk in enumerate(chunks):
            yield i, run_chunk(self.model, self.prepared, chunk, self.workers, traces)

    def close(self) -> None:
        """Nothing to release."""


class DaskExecutor:
    """Run chunks as tasks on an existing Dask cluster.

    Parameters
    ----------
    model : sim_backend.model.Model
        The simulation model, sent once to the workers (it must pickle).
    prepared : object
        Sent once to the workers.
    scheduler : str
        Scheduler address, e.g. ``tcp://127.0.0.1:8786``.
    timeout : float
        Seconds to wait for the scheduler [s].

    Raises
    ------
    HobmError
        dask.distributed is not installed, or the scheduler cannot be reached.
    """

    name = "dask"

    def __init__(self, model, prepared: Any, scheduler: str, timeout: float = 3.0):
        try:
            from distributed import Client
        except ImportError:
            raise HobmError("the dask executor needs dask.distributed: "
                            "pip install 'hobm-doe[dask]'") from None
        _check_address(scheduler)
        _check_reachable(scheduler, min(timeout, 2.0))
        _quiet_distributed()
        self.scheduler = scheduler
        try:
            self.client = Client(scheduler, timeout=timeout, set_as_default=False)
        except Exception as exc:  # a listener that is no scheduler fails in any of distributed's ways
            raise HobmError(f"cannot reach the Dask scheduler at {scheduler!r} "
                            f"({_reason(exc)}); is it a running scheduler's address?") from None
        self.model, self.prepared = model, prepared
        # scattered once, so a thousand tasks do not each carry the model
        self._model_f, self._prepared_f = self.client.scatter([model, prepared], broadcast=True)
        self.workers = max(1, sum(self.client.nthreads().values()))

    @classmethod
    def from_options(cls, model, prepared: Any, workers: int, scheduler: str | None) -> "DaskExecutor":
        """The cluster at ``scheduler`` (required; its workers decide the parallelism)."""
        if not scheduler:
            raise HobmError("the dask executor needs the address of a running scheduler: "
                            "--scheduler tcp://HOST:PORT (or [execution] scheduler)")
        return cls(model, prepared, scheduler)

    def default_batch_size(self, n_runs: int) -> int:
        """About four tasks per worker thread, at most 32 runs each, to balance load."""
        return max(1, min(32, math.ceil(n_runs / (4 * self.workers))))

    def map(self, chunks: Sequence[Sequence[Mapping[str, float]]], traces: bool = False
            ) -> Iterator[tuple[int, list[RunOutcome]]]:
        """Yield ``(index, outcomes)`` for each chunk as it completes (any order)."""
        from distributed import as_completed

        futures = {}
        for i, chunk in enumerate(chunks):
            fut = self.client.submit(run_chunk, self._model_f, self._prepared_f, list(chunk), 1,
                                     traces, pure=False)
            futures[fut] = i
        # this client is not the process default (set_as_default=False): name its loop
        try:
            for fut in as_completed(futures, loop=self.client.loop):
                yield futures[fut], fut.result()
                fut.release()
        except (GeneratorExit, KeyboardInterrupt):
            raise
        except Exception as exc:
            # a run's own failure is recorded by run_chunk; this is the cluster: a scheduler or a
            # worker lost. What finished is committed, so the same command resumes from it
            raise HobmError(f"the Dask cluster at {self.scheduler!r} failed mid-run ({_reason(exc)}); the runs "
                            "finished so far are stored: run the same command again once the cluster "
                            "is back, to simulate only the rest") from None

    def close(self) -> None:
        """Disconnect from the scheduler (the cluster keeps running); quick even when it is gone."""
        import contextlib

        with contextlib.suppress(Exception):
            self.client.close(timeout=2)


def _quiet_distributed() -> None:
    """Keep distributed's own log lines (tracebacks of a lost connection) off the terminal.

    What goes wrong reaches the user as one line, from :class:`DaskExecutor`.
    """
    import logging

    for name in ("distributed", "distributed.client", "distributed.core", "distributed.comm",
                 "distributed.batched", "distributed.utils", "distributed.worker"):
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)


def _reason(exc: BaseException) -> str:
    """One line saying what ``exc`` is (its class, and its message if it has one)."""
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _check_reachable(scheduler: str, timeout: float) -> None:
    """Refuse, within ``timeout`` seconds, an address where nothing listens (before a Client is made).

    A Client made for a dead address waits its whole timeout, and the half-made
    one's cleanup stalls and prints a traceback when it is collected.
    """
    import socket

    from distributed.comm.addressing import parse_address, parse_host_port

    scheme, location = parse_address(scheduler)
    if scheme not in ("tcp", "tls"):
        return  # inproc, ucx, ws: no plain socket to try
    host, port = parse_host_port(location)
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        why = f"no answer in {timeout:g} s" if isinstance(exc, TimeoutError) else (exc.strerror or _reason(exc))
        raise HobmError(f"cannot reach the Dask scheduler at {scheduler!r} ({why}); start it, or give "
                        "its address with --scheduler tcp://HOST:8786") from None


def _check_address(scheduler: str) -> None:
    """Refuse a scheduler address Dask cannot parse, before a Client is made of it."""
    from distributed.comm.addressing import parse_address, parse_host_port

    if scheduler.split("://", 1)[0].lower() in ("http", "https"):
        raise HobmError(f"--scheduler / [execution] scheduler {scheduler!r} is a web address (the dashboard's?); "
                        "the scheduler's is like tcp://host:8786")
    try:
        _, location = parse_address(scheduler)
        parse_host_port(location)
    except (ValueError, TypeError) as exc:
        raise HobmError(f"--scheduler / [execution] scheduler {scheduler!r} is not a scheduler address "
                        f"like tcp://host:8786 ({exc})") from None


def make_executor(kind: str, model, prepared: Any, workers: int, scheduler: str | None):
    """The executor a study asks for.

    Parameters
    ----------
    kind : str
        ``[execution] executor`` or ``--executor``: a name of :data:`EXECUTORS`.
    model : sim_backend.model.Model
        The simulation model.
    prepared : object
        ``model.prepare(study.fixed)``.
    workers : int
        Local threads (ignored by dask, whose cluster decides).
    scheduler : str or None
        Required for dask.
    """
    return EXECUTORS.load(kind).from_options(model, prepared, workers, scheduler)
