"""What a campaign reports: progress events, its summary and the content of ``timings.json``.

Kept free of numpy, pandas and the models, so that a rerun of a finished
folder (:mod:`doe.rerun`) can answer with a :class:`RunSummary` and write
``timings.json`` without importing them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from doe.folder.atomic import write_json


@dataclass(frozen=True)
class ProgressEvent:
    """What a progress callback is told after every committed chunk (or step of a phase).

    Attributes
    ----------
    phase : str
        ``"design"``, ``"validation"``, ``"limit"``, ``"refine"``, ``"workspace"`` or ``"report"``.
    done, total : int
        Runs (points, steps) finished and to do in this phase of this invocation.
    elapsed : float
        Seconds since the phase started [s].
    label : str
        What to call the phase on screen when it says more than ``phase`` (a
        refinement round's number and its current error); "" for ``phase``.
    unit : str
        What ``done`` counts, on screen: "" for simulated runs (root searches in
        the ``"limit"`` phase); ``"steps"`` for the phases that simulate nothing.
    """

    phase: str
    done: int
    total: int
    elapsed: float
    label: str = ""
    unit: str = ""


class PhaseProgress:
    """The progress events of a phase counted in steps known in advance: ``start``, then ``step`` after each.

    ``callback`` is the campaign's progress callback (None: nothing is told); the
    last step tells ``done == total``, which ends the phase's bar.
    """

    def __init__(self, callback, phase: str, total: int, unit: str = "steps"):
        self.callback, self.phase, self.total, self.unit = callback, phase, int(total), unit
        self.done = 0
        self.t0 = time.perf_counter()

    def _tell(self) -> None:
        if self.callback is not None:
            self.callback(ProgressEvent(self.phase, self.done, self.total, time.perf_counter() - self.t0,
                                        unit=self.unit))

    def start(self) -> "PhaseProgress":
        self.t0 = time.perf_counter()
        self._tell()
        return self

    def step(self, n: int = 1) -> None:
        self.done = min(self.total, self.done + n)
        self._tell()

    def at(self, done: int, total: int) -> None:
        """Tell ``done`` of ``total`` (a callee that counts its own steps: ``progress=bar.at``)."""
        self.done, self.total = int(done), int(total)
        self._tell()


@dataclass(frozen=True)
class RunSummary:
    """What :func:`run_study` did.

    Attributes
    ----------
    out : Path
        The output folder.
    runs_total : int
        Design runs.
    runs_simulated : int
        Simulations done in this invocation (design, validation, limit checks and refinement).
    runs_failed : list of dict
        ``{"run_id", "reason"}`` of each failed design run (left out of the fit).
    timings : dict
        The content of ``timings.json``.
    files : list of Path
        Files written.
    surrogate : object or None
        The fitted ``surrogate.ResponseSurface``; None also when ``surrogate.json``
        was kept because nothing it is made from changed (``surrogate.load`` it).
    workspace : sim_backend.workspace.WorkspaceAnalysis or None
        The analysis behind ``workspace/workspace.json`` (models with a task);
        None also when ``workspace.json`` and its maps were kept unchanged.
    clock : Timings or None
        The campaign's timings, for whoever writes ``timings.json`` again later
        (``doe run`` adds the maps' and the report's seconds).
    workspace_key : str or None
        Content key of the workspace analysis: the maps drawn from it are
        recorded under it in ``manifest.json``.
    answer : dict or None
        The headline answer (:func:`doe.answer.headline_answer`); None without a question.
    """

    out: Path
    runs_total: int
    runs_simulated: int
    runs_failed: list
    timings: dict
    files: list = field(default_factory=list)
    surrogate: Any = None
    workspace: Any = None
    clock: Any = None
    #: why no surrogate could be fitted (too many failed runs, say); None when it was, or not asked for
    fit_error: str | None = None
    workspace_key: str | None = None
    answer: dict | None = None

    @property
    def results(self):
        """The design runs as a DataFrame (``results.csv``: factors, responses, status, reason)."""
        import pandas as pd

        return pd.read_csv(self.out / "results.csv")

    def _repr_html_(self) -> str:
        import html

        res = self.results
        failed = len(self.runs_failed)
        head = (f"<p><b>{html.escape(str(self.out))}</b>: {self.runs_total} design runs, {failed} failed, "
                f"{self.runs_simulated} simulated in this invocation, "
                f"{float(self.timings.get('total', 0.0)):.3g} s</p>")
        return head + res.to_html(index=False, float_format=lambda v: f"{v:.6g}", max_rows=30)


@dataclass
class Timings:
    """The content of ``timings.json`` as it grows: seconds per phase, counts, notes.

    Attributes
    ----------
    t_start : float
        ``time.perf_counter()`` at the start of the invocation [s].
    phases : dict of str to float
        Seconds per phase, in the order they ran [s].
    notes : list of str
    counts : dict
        The campaign's counts (runs, steps, workers, executor, seed, study hash).
    simulation : float
        Wall time spent inside the executor's batches (every simulator run of the
        design, the validation set, the limit checks and the refinement), summed
        over this invocation by :meth:`doe.campaign.simulation.SimulationService.ensure` [s].
    """

    t_start: float
    phases: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    counts: dict = field(default_factory=dict)
    simulation: float = 0.0

    def to_dict(self) -> dict:
        """``timings.json`` now: ``total`` is the time since ``t_start`` [s].

        ``simulation_seconds`` is the wall time spent waiting on the executor's
        batches (:attr:`simulation`), not whole phases: the fits, root-finding
        bookkeeping, store commits and trace writing between batches are left
        out, so ``total`` minus it is the time spent on everything else [s].
        """
        return {"phases": {k: round(v, 6) for k, v in self.phases.items()},
                "total": round(time.perf_counter() - self.t_start, 6),
                "simulation_seconds": round(self.simulation, 6),
                **self.counts, "notes": self.notes}

    def write(self, out) -> Path:
        """Write ``out/timings.json``."""
        return write_json(self.to_dict(), Path(out) / "timings.json")
