"""The simulation service: the one way a campaign obtains runs.

A step, the limit check (:mod:`doe.limits`) and the refinement
(:mod:`doe.refine`) ask :meth:`SimulationService.ensure` for the runs of some
points. The service returns what the result store holds, simulates what it
lacks (repeated points once) on the executor, chunk by chunk, commits each
chunk to the store as it arrives, tells the progress callback, and counts the
runs, the steps and the seconds spent waiting on the executor.

Running out of memory is the machine's state, not a run's result: it ends the
campaign in one line (:class:`~doe.errors.ResourceError`) and nothing is
stored for the runs in progress, so the same command simulates them later.
"""

from __future__ import annotations

import time
from typing import Callable, Iterable, Iterator, Mapping, Sequence

import numpy as np

from doe.errors import ResourceError
from doe.execution import Executor
from doe.folder.store import ResultStore, RunKeys, StoredRun
from doe.summary import ProgressEvent

ProgressCallback = Callable[[ProgressEvent], None]
#: ``on_chunk(indices, outcomes)``: a chunk's raw outcomes, before they are committed
ChunkCallback = Callable[[list[int], list], None]


class SimulationService:
    """Runs of points, from the store or simulated (see the module docstring).

    Parameters
    ----------
    store : ResultStore
        The folder's open result store.
    executor : Executor
        What runs the simulations (:func:`doe.execution.make_executor`).
    fingerprint : str
        The prepared model's fingerprint: part of every run's store key.
    require : sequence of str
        Responses a stored run must hold to count as stored (else it is simulated again).
    batch_size : int, optional
        Runs per committed chunk (default: chosen by the executor).
    progress : callable, optional
        Called with a :class:`~doe.summary.ProgressEvent` after each committed chunk.

    Attributes
    ----------
    runs_simulated, steps_simulated : int
        Runs and simulator steps simulated by this service.
    simulation_seconds : float
        Wall time spent waiting on the executor's chunks [s] (``simulation_seconds``
        of ``timings.json``): what the caller does between two chunks is not counted.
    """

    def __init__(self, store: ResultStore, executor: Executor, fingerprint: str,
                 require: Sequence[str] = (), batch_size: int | None = None,
                 progress: ProgressCallback | None = None):
        self.store, self.executor, self.fingerprint = store, executor, fingerprint
        self.require = tuple(require)
        self.batch_size, self.progress = batch_size, progress
        self.runs_simulated = 0
        self.steps_simulated = 0
        self.simulation_seconds = 0.0

    @classmethod
    def for_plan(cls, plan, store: ResultStore, executor: Executor, batch_size: int | None = None,
                 progress: ProgressCallback | None = None) -> "SimulationService":
        """The service of a :class:`~doe.campaign.plan.Plan`: its fingerprint, and every response its study reads."""
        study = plan.study
        return cls(store, executor, plan.fingerprint, require=(*study.responses, study.analysis.response),
                   batch_size=batch_size, progress=progress)

    def keys(self, points: Sequence[Mapping[str, float]]) -> RunKeys:
        """The store key of each point (model parameter -> value), as a compact sequence of strings."""
        return RunKeys.of(self.fingerprint, points)

    def tell(self, phase: str, done: int, total: int, t0: float, label: str = "") -> None:
        """Tell the progress callback (if any) that ``done`` of ``total`` are finished since ``t0``."""
        if self.progress:
            self.progress(ProgressEvent(phase, done, total, time.perf_counter() - t0, label))

    def ensure(self, points: Sequence[Mapping[str, float]], kind: str,
               force: Sequence[bool] | None = None, on_chunk: ChunkCallback | None = None,
               quiet: bool = False, label: str = "", keep: bool = True) -> dict[str, StoredRun]:
        """Make sure every point is in the store; return the stored runs by key.

        Parameters
        ----------
        points : sequence of dict
            Model parameter -> value, one per run.
        kind : str
            What the runs are for (``"design"``, ``"validation"``, ``"limit"``,
            ``"refine"``): stored with each run and named in progress events.
        force : sequence of bool, optional
            ``force[i]`` simulates point i again even if stored (a missing trace).
        on_chunk : callable, optional
            ``on_chunk(indices, outcomes)`` sees each chunk's raw outcomes before
            they are committed (traces are written first), and asks the executor
            for the traces.
        quiet : bool
            Tell the progress callback nothing (single root-finding evaluations:
            the caller reports per limit point instead).
        label : str
            The progress events' :attr:`~doe.summary.ProgressEvent.label`.
        keep : bool
            False: hold no run and return an empty dict; the caller reads the
            store afterwards, a slice at a time (a design of 10^5 runs, whose
            runs together would take more memory than the rest of the campaign).

        Returns
        -------
        dict of str to StoredRun
            Every point's run (and any other stored run of the same keys); empty
            when ``keep`` is false.
        """
        keys = self.keys(points)
        # a stored row that fails its checksum or lacks a response counts as missing
        if keep:
            stored = present = self.store.get_many(keys, require=self.require)
        else:
            stored, present = {}, self.store.trusted_keys(keys, require=self.require)
        # each key's first row that is missing or forced; repeated points are simulated once
        need = np.fromiter((k not in present for k in keys), dtype=bool, count=len(keys)) if present else \
            np.ones(len(keys), dtype=bool)
        if force is not None:
            need |= np.asarray(force, dtype=bool)
        idx = keys.first_of_each(need)
        if not idx.size:
            return stored
        bs = self.batch_size or self.executor.default_batch_size(len(idx))
        chunks_idx = _Chunks(idx, bs)
        chunks = _ChunkPoints(points, chunks_idx)
        t0, done = time.perf_counter(), 0
        phase = None if quiet else kind
        if phase and self.progress:
            self.progress(ProgressEvent(kind, 0, len(idx), 0.0, label))
        for c, outcomes in self._timed(out_of_memory_is_fatal(
                self.executor.map(chunks, traces=on_chunk is not None))):
            if on_chunk is not None:
                on_chunk(chunks_idx[c], outcomes)
            rows = [StoredRun(keys[i], points[i], o.status, dict(o.responses), o.reason or "",
                              int(o.steps), kind) for i, o in zip(chunks_idx[c], outcomes)]
            self.store.put_many(rows)
            if keep:
                for r in rows:
                    stored[r.key] = r
            done += len(rows)
            self.runs_simulated += len(rows)
            self.steps_simulated += sum(r.steps for r in rows)
            if phase:
                self.tell(kind, done, len(idx), t0, label)
        return stored

    def _timed(self, results: Iterable) -> Iterator:
        """Yield ``results``, adding the wall time each item takes to arrive to :attr:`simulation_seconds`.

        Only the executor's own time is counted (a local batch's run, a Dask
        chunk's wait): what the caller does with each chunk between two items
        (traces, store commits, progress) is not simulation.
        """
        it = iter(results)
        while True:
            t = time.perf_counter()
            try:
                item = next(it)
            except StopIteration:
                self.simulation_seconds += time.perf_counter() - t
                return
            self.simulation_seconds += time.perf_counter() - t
            yield item


class _Chunks(Sequence):
    """Indices of the points to simulate, ``size`` at a time (chunk ``c``: a list of ints, made when asked for)."""

    def __init__(self, idx: np.ndarray, size: int):
        self._idx, self._size = idx, int(size)

    def __len__(self) -> int:
        return -(-len(self._idx) // self._size)

    def __getitem__(self, c: int) -> list[int]:
        if not -len(self) <= c < len(self):
            raise IndexError(c)
        c %= len(self)
        return self._idx[c * self._size:(c + 1) * self._size].tolist()


class _ChunkPoints(Sequence):
    """Each chunk's points, made when the executor asks for them: a local campaign of 10^5 runs
    never holds every point as a dict at once (a Dask executor submits every chunk at the start)."""

    def __init__(self, points: Sequence[Mapping[str, float]], chunks: _Chunks):
        self._points, self._chunks = points, chunks

    def __len__(self) -> int:
        return len(self._chunks)

    def __getitem__(self, c: int) -> list[Mapping[str, float]]:
        return [self._points[i] for i in self._chunks[c]]


def out_of_memory_is_fatal(results: Iterable) -> Iterator:
    """Yield ``results``; a MemoryError ends the campaign in one line (nothing is stored for its chunk).

    A run stored as failed for want of memory would never be simulated again.
    """
    try:
        yield from results
    except MemoryError:
        raise ResourceError("out of memory while simulating: nothing was stored for the runs in progress; "
                            "run again with fewer --workers or a smaller [execution] batch_size") from None
