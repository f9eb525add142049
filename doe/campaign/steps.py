"""Declared steps and the one loop that runs them.

A :class:`Step` declares what it reads (its content ``key``: a
:func:`~doe.folder.keys.content_key` of the files, settings and code it is
made from), what it ``writes`` (folder-relative names) and how to ``run``.
:func:`run_steps` is the only place that decides freshness: for each step it
computes the key, asks the folder's :class:`~doe.folder.manifest.Manifest`
whether every file the step writes is current under it, and then either keeps
them (a note in ``timings.json``) or runs the step and records each file it
returns under the key. A step without a key, or without files to keep, runs
every time (it reads the result store, which answers at once for stored runs)
and its files are recorded under the study hash (or under the key, when it has
one). A phase added as a step is therefore fresh exactly when its inputs are.

The steps of a study are listed in :mod:`doe.campaign.study_steps`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

from doe.folder.manifest import Manifest
from doe.summary import Timings


@dataclass
class Context:
    """What the steps of one invocation share: the folder, its manifest, the clock, what was made.

    Attributes
    ----------
    out : Path
        The results folder.
    manifest : Manifest
        The folder's manifest, this invocation's session of it.
    clock : Timings
        Phases, notes and counts of ``timings.json``.
    study_hash : str
        Recorded with every file; the key of a file whose step has none.
    files : list of Path
        Every file written so far.
    progress : callable or None
        The invocation's progress callback (:class:`~doe.summary.ProgressEvent`), for a
        step that tells its own progress (the report).
    svg : bool or None
        Write SVG copies of the figures and maps beside their PNGs (``--svg``);
        None: as the study's ``[report] svg`` says.
    """

    out: Path
    manifest: Manifest
    clock: Timings
    study_hash: str
    files: list = field(default_factory=list)
    progress: Callable | None = None
    svg: bool | None = None

    def record(self, path, key: str | None = None) -> None:
        """Add ``path`` (written) to :attr:`files` and record it under ``key`` (default: the study hash)."""
        path = Path(path)
        self.files.append(path)
        self.manifest.record(path.relative_to(self.out).as_posix(), key or self.study_hash)


@dataclass(frozen=True)
class Step:
    """One step of a campaign (see the module docstring).

    Attributes
    ----------
    name : str
        What the step makes, for readers and tests (``"fit"``, ``"report"``).
    run : callable
        ``run(ctx, key) -> iterable of Path``: makes the step's files and returns
        those to record (a step may record others itself, e.g. a trace before
        its run is committed). ``key`` is the step's key (or None).
    key : callable, optional
        ``key(ctx) -> str or None``: the content key of what the step reads.
    writes : callable, optional
        ``writes(ctx) -> sequence of str``: the files kept, without running the
        step, while every one is current under ``key``. Empty: the step always runs.
    when : callable, optional
        ``when(ctx) -> bool``: whether the study has this step at all.
    kept : callable, optional
        ``kept(ctx, names) -> str``: the note of a kept step.
    fresh : callable, optional
        ``fresh(ctx, names, key) -> bool`` for a step whose files are not all
        keyed alike (the report: each figure is keyed by what it is drawn from);
        default: every name current under ``key`` (:meth:`Manifest.all_fresh`).
    phase : str, optional
        The ``timings.json`` phase the step's seconds are added to.
    subphases : callable, optional
        ``subphases(ctx) -> sequence of str``: phases the step's ``run`` times
        itself (the limit check and the refinement inside the fit); their
        seconds are not counted in :attr:`phase` too, and a kept step shows
        them as 0.
    """

    name: str
    run: Callable[[Any, str | None], Iterable[Path] | None]
    key: Callable[[Any], str | None] | None = None
    writes: Callable[[Any], Sequence[str]] | None = None
    when: Callable[[Any], bool] | None = None
    kept: Callable[[Any, Sequence[str]], str] | None = None
    fresh: Callable[[Any, Sequence[str], str], bool] | None = None
    phase: str | None = None
    subphases: Callable[[Any], Sequence[str]] | None = None


def is_kept(step: Step, ctx: Context, key: str | None) -> tuple[bool, list[str]]:
    """Whether ``step``'s files are all current under ``key`` (they are then claimed), and their names."""
    names = list(step.writes(ctx)) if step.writes is not None else []
    if key is None or not names:
        return False, names
    if step.fresh is not None:
        return step.fresh(ctx, names, key), names
    return ctx.manifest.all_fresh(names, key), names


def run_steps(steps: Sequence[Step], ctx: Context) -> None:
    """Run or keep each step in order (see the module docstring)."""
    for step in steps:
        if step.when is not None and not step.when(ctx):
            continue
        t = time.perf_counter()
        phases = ctx.clock.phases
        inner = list(step.subphases(ctx)) if step.subphases is not None else []
        before = sum(phases.get(p, 0.0) for p in inner)
        key = step.key(ctx) if step.key is not None else None
        kept, names = is_kept(step, ctx, key)
        if kept:
            for p in inner:
                phases[p] = 0.0
            if step.kept is not None:
                ctx.clock.notes.append(step.kept(ctx, names))
        else:
            for path in step.run(ctx, key) or ():
                ctx.record(path, key)
        if step.phase is not None:
            own = time.perf_counter() - t - (sum(phases.get(p, 0.0) for p in inner) - before)
            phases[step.phase] = phases.get(step.phase, 0.0) + own
