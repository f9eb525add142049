"""Sequential refinement of a surrogate against the simulator (the ``[refine]`` table).

The paper's quadratic on a 15-point CCD cannot follow a response that is the
larger of two smooth mechanisms. Refinement fits a more flexible kind
(``[refine] kind``: by default the maximum of GPs of the mechanisms, when the
model declares the response their maximum) and adds simulations where its limit is least certain,
until the limit agrees with the simulator's own to ``tolerance`` on a grid of
the other factors it never trained on, or ``budget`` runs are spent.

Two grids of the other factors are used, and kept apart:

*check grid* (``[refine] grid``, by default 5 levels of each other factor)
    where the limit must hold. The simulator's own first-crossing limit
    (:func:`doe.limits.true_limits`) is found there once, warm-started at the
    first surrogate's limit; those runs never train the surrogate, so every
    round's error on this grid is an out-of-sample error.
*candidate grid*
    the points of the grid with ``2 n - 1`` levels per factor (the check
    grid's levels and the midpoints between them) that are not check points.
    New runs are placed here, on the current predicted contour: at
    (candidate, predicted limit). A run on the contour is the most informative
    one for the limit there.

Each round (all deterministic: the same study gives the same numbers on any
worker count, and a rerun after ``kill -9`` replays the stored runs):

1. fit ``kind`` on the training runs (design, validation and earlier rounds); a
   GP keeps its hyperparameters from round to round (the new runs only condition
   it) and re-optimises them, warm-started, when the runs have grown by
   :data:`REOPTIMISE_GROWTH`, never after the simulator's check;
2. once the surrogate is sure of itself (its nominal and conservative limits, or
   its limits from one round to the next, differ by at most half the tolerance),
   find the simulator's limits on the check grid (once); then compare its limit
   with the simulator's on the check grid: the maximum and
   median relative error, points above the tolerance, status mismatches (one
   row of ``refine.csv``); stop at the tolerance, or when the next batch would
   pass the budget;
3. score each candidate by how uncertain its limit is, the gap between the
   nominal and the conservative limit (``confidence``) as a fraction of the
   solve range, plus the excess error of the check points next to it (where
   the simulator disagrees); pick ``batch`` of them greedily, each pick
   discounting its neighbours so the batch spreads; after the check, first up
   to half a batch of runs either side of the predicted limit's jumps next to
   check points the simulator disagrees with, at the inner branch's limit
   (:func:`_jump_probes`);
4. simulate the picks in one parallel ``ensure`` call into the crash-safe
   store, add them to the training runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from doe.folder.store import run_key
from doe.grids import grid_points
from doe.limits import point_key, surrogate_limits, true_limits

if TYPE_CHECKING:
    from doe.campaign.simulation import SimulationService

#: brentq's tolerance at a check point, as a fraction of ``tolerance`` x the solve range:
#: the simulator's limit is found far more finely than the error it judges
CHECK_XTOL = 0.05
#: values of the solve factor scanned at a check point below its bracket (range ends included):
#: the resolution at which an infeasible band before the first crossing is seen
CHECK_SCAN = 5
#: refinement rounds run on the surrogate's own uncertainty until the largest relative gap
#: between its nominal and conservative limit, or the largest relative change of its limits
#: on the check grid since the previous round, is at most this fraction of ``tolerance``;
#: then the simulator checks the grid
UNCERTAINTY_FRACTION = 0.5

#: refinement stops when every check point is within this fraction of ``tolerance``: the fresh
#: verification points see the region between the checks, where the error is larger
STOP_FRACTION = 0.5

#: the surrogate's hyperparameters are re-optimised (warm-started at the last ones) when the
#: training runs have grown by this factor since they were last optimised; in the rounds
#: between, the new runs only condition the surrogate on its kept hyperparameters, which is
#: cheap and keeps a round's accuracy from jumping with a new optimum of the likelihood
REOPTIMISE_GROWTH = 1.5


@dataclass
class RefineResult:
    """What :func:`refine` did.

    Attributes
    ----------
    surrogate : object
        The last fit (the refined surrogate).
    rounds : DataFrame
        The ``refine.csv`` table.
    limits : DataFrame
        The ``limits.csv`` table (the check grid).
    stop : str
        ``"tolerance"``, ``"budget"`` or ``"no candidates"``.
    keys : set of str
        Store keys of every run refinement used (checks and new runs).
    training : DataFrame
        The runs the refined surrogate was fitted to.
    truths : dict
        The simulator's limit at each check point (:func:`doe.limits.point_key`
        -> :func:`doe.limits.true_limits` row), for reuse by the limit checks.
    verification : dict or None
        The refined surrogate's verification record (:func:`doe.refine_verify.verify`), once made.
    """

    surrogate: Any
    rounds: pd.DataFrame
    limits: pd.DataFrame
    stop: str
    keys: set = field(default_factory=set)
    training: pd.DataFrame | None = None
    truths: dict = field(default_factory=dict)
    verification: dict | None = None


def candidate_points(others, grid_levels: Sequence[int], check: Sequence[Mapping[str, float]]
                     ) -> list[dict[str, float]]:
    """The (4 n - 3)-level grid of the other factors without the check points."""
    fine = grid_points(others, tuple(4 * n - 3 for n in grid_levels))
    taken = {tuple(round(p[f.name], 12) for f in others) for p in check}
    return [p for p in fine if tuple(round(p[f.name], 12) for f in others) not in taken]


def relative_errors(values: np.ndarray, truths: np.ndarray) -> np.ndarray:
    """|value - truth| / |truth|; 0 when both are NaN (no limit), inf when only one is."""
    v, t = np.asarray(values, float), np.asarray(truths, float)
    both = np.isnan(v) & np.isnan(t)
    one = np.isnan(v) ^ np.isnan(t)
    with np.errstate(invalid="ignore", divide="ignore"):
        err = np.abs(v - t) / np.maximum(np.abs(t), 1e-300)
    return np.where(both, 0.0, np.where(one, np.inf, err))


def refine(plan, sim: SimulationService, training: pd.DataFrame, fit: Callable[[pd.DataFrame], Any],
           seen_keys: set, known: Mapping[tuple, dict] | None = None,
           progress: Callable[[int, float], None] | None = None,
           extra_checks: Sequence[Mapping[str, float]] = (), budget: int | None = None,
           first_round: int = 0, extra_origins: Sequence[str] = ()) -> RefineResult:
    """Run the refinement rounds of ``plan.study.refine`` (see the module docstring).

    Parameters
    ----------
    plan : Plan
    sim : SimulationService
        Gives every run (``ensure``).
    training : DataFrame
        Finished runs to start from: every factor (natural units) and the response.
    fit : callable
        ``fit(table, **options) -> surrogate`` with ``limit(..., confidence=)`` and
        ``refit_options``; ``options`` are those ``refit_options`` gave (kept or
        warm-started hyperparameters, see :data:`REOPTIMISE_GROWTH`).
    seen_keys : set of str
        Store keys of the study's runs so far (design, validation), for the
        ``simulations`` column.
    known : mapping, optional
        Simulator limits already found (:func:`doe.limits.limit_checks`'s
        ``truths_out``), reused at the check points they cover.
    progress : callable, optional
        ``progress(round, max_error)`` after each round (NaN before the check).
    extra_checks : sequence of dict
        Points checked beside the grid (earlier verification points that are no
        longer fresh); their simulator limits should be in ``known``.
    budget : int, optional
        New runs this call may add [default: ``[refine] budget``].
    first_round : int
        Number of the first round (``refine.csv``'s ``round`` runs on across calls).
    extra_origins : sequence of str
        ``limits.csv``'s ``origin`` of each extra check (default ``"verify"``).

    Returns
    -------
    RefineResult
    """
    study, an, rf = plan.study, plan.study.analysis, plan.study.refine
    names = study.factor_names
    columns = names + [an.response] + [c for c in rf.components if c != an.response]
    r = _Rounds(plan, sim, fit, training[columns].reset_index(drop=True), set(seen_keys), dict(known or {}),
                _grids([f for f in study.factors if f.name != an.solve], rf, extra_checks),
                rf.budget if budget is None else int(budget))
    rnd = first_round
    while True:
        stop, err, va, sa, unc_a = r.assess(rnd, progress)
        if stop:
            break
        probes, probe_keys = _jump_probes(plan, r, err, rf.batch // 2)
        new_points, new_keys = _choose_batch(plan, r.g, r.others, r.solve, an.side, va, sa,
                                             _scores(r.g, unc_a, err, rf.tolerance), r.keys | set(probe_keys),
                                             rf.batch - len(probes))
        new_points, new_keys = probes + new_points, probe_keys + new_keys
        if not new_points:
            r.rows[-1]["stop"] = stop = "no candidates"
            break
        r.grow(rnd, new_points, new_keys, columns, len(names))
        rnd += 1

    if r.L is None:  # stopped for want of new runs before the check was due
        check_runs = r.simulator_check(r.preds[-1][0])
        r.rows[-1].update(check_runs=check_runs, simulations=len(r.keys), checked=True)
        # a checked row carries its errors against that check (_judge_rounds fills unchecked rows only)
        _checked_errors(r.rows[-1], *r.preds[-1], r.L, r.Ls, rf.tolerance)
    _judge_rounds(r.rows, r.preds, r.L, r.Ls, rf.tolerance)
    table = _limits_table(r.rs, an, rf, r.solve, r.g.check, r.preds[-1], r.L, r.Ls, r.conservative,
                          origins=list(extra_origins) or None)
    return RefineResult(r.rs, pd.DataFrame(r.rows), table, stop, r.keys, r.train,
                        {point_key(p): t for p, t in zip(r.g.check, r.truths)})


class _Rounds:
    """The state of one :func:`refine` call between its rounds, and the two halves of a round.

    :meth:`assess` fits nothing: it reads the current surrogate's limits, has the
    simulator check them once they are due and records the round's row;
    :meth:`grow` simulates a batch, adds it to the training runs and refits.
    """

    def __init__(self, plan, sim, fit, train, keys, known, g, budget):
        self.plan, self.sim, self.fit, self.train, self.keys, self.known, self.g = (
            plan, sim, fit, train, keys, known, g)
        self.an, self.rf = plan.study.analysis, plan.study.refine
        self.solve = plan.study.factor(self.an.solve)
        self.others = [f for f in plan.study.factors if f.name != self.an.solve]
        self.budget = budget
        self.L: np.ndarray | None = None  # the simulator's limits on the check grid, once checked
        self.conservative = None  # the last round's conservative limits and statuses on the check grid
        self.Ls: list = []
        self.truths: list = []
        self.rows: list[dict] = []
        self.preds: list = []
        self.refine_runs = self.added = 0
        self.rs = fit(train)
        self.optimised_at = len(train)
        # what the current surrogate's hyperparameters are (refine.csv): "optimised" by the first fit,
        # then "kept" or "re-optimised" (warm-started); "fitted" for a kind without any (the quadratic)
        self.hyper = "optimised" if self.rs.refit_options() else "fitted"

    def simulator_check(self, hints) -> int:
        """The simulator's limits on the check grid (:func:`_check`), warm-started at ``hints``; how many runs were new."""
        self.truths = _check(self.plan, self.sim, self.an, self.rf, self.solve, self.g.check, hints, self.known)
        before = len(self.keys)
        for t in self.truths:
            self.keys.update(t["keys"])
        self.L = np.array([t["true_limit"] for t in self.truths])
        self.Ls = [t["true_status"] for t in self.truths]
        return len(self.keys) - before

    def assess(self, rnd: int, progress):
        """Round ``rnd``'s limits, the check once due, its ``refine.csv`` row; why refinement stops ("" to go on).

        Returns ``(stop, err, va, sa, unc_a)``: the stop, the errors on the check
        grid (None before the check), and the candidates' limits, statuses and
        uncertainty for choosing the next batch (None when refinement stops
        without having needed them).

        The candidates are scanned only when something reads them: whether the
        check is due, when neither settled limits nor a full budget already make
        it due, and the next batch. A round that ends refinement after the check
        leaves them out, so its ``max_rel_uncertainty`` is the check grid's.
        """
        an, rf, g = self.an, self.rf, self.g
        v, s, self.conservative, unc_c = _check_grid_limits(self.rs, an, rf, g, self.solve)
        full = self.refine_runs + rf.batch > self.budget
        cand = None
        check_runs = 0
        if self.L is None:
            due = _check_due(v, self.preds, g, rf.tolerance, math.inf, full)
            if not due:
                cand = _candidate_limits(self.rs, an, rf, g, self.solve)
                due = _check_due(v, self.preds, g, rf.tolerance, _largest(unc_c, cand), full)
            if due:
                # the simulator check, once: warm-started at a surrogate that is already sure of
                # itself, so a bracket of +-tolerance/2 around its limit usually holds
                check_runs = self.simulator_check(v)
        row = _round_row(rnd, self.added, check_runs, len(self.keys), self.refine_runs, len(self.train),
                         self.hyper, _largest(unc_c, cand), self.L)
        self.rows.append(row)
        self.preds.append((v, s))
        err, stop = None, ""
        if self.L is not None:
            err, reached = _checked_errors(row, v, s, self.L, self.Ls, rf.tolerance)
            stop = "tolerance" if reached else ""
        if not stop:
            stop = "budget" if full else ("no candidates" if not g.cands else "")
        if not stop and cand is None:  # a batch follows: it is chosen on the candidates
            cand = _candidate_limits(self.rs, an, rf, g, self.solve)
            row["max_rel_uncertainty"] = _largest(unc_c, cand)
        if progress is not None:
            progress(rnd, row["max_rel_error"])
        row["stop"] = stop
        return (stop, err) + (cand if cand is not None else (None, None, None))

    def grow(self, rnd: int, new_points, new_keys, columns, n_factors) -> None:
        """Simulate the batch of round ``rnd`` into the store, add its finished runs, refit."""
        last = self.rows[-1]["max_rel_error"]
        said = (f"error {100 * last:.2g} %" if math.isfinite(last)
                else f"uncertainty {100 * self.rows[-1]['max_rel_uncertainty']:.2g} %")  # before the check
        stored = self.sim.ensure(new_points, "refine", label=f"refine round {rnd + 1} ({said})")
        self.keys.update(new_keys)
        self.refine_runs += len(new_points)
        self.added = len(new_points)
        new_rows = _training_rows(self.plan.study.factors, columns[n_factors:], new_points, new_keys, stored)
        if new_rows:
            self.train = pd.concat([self.train, pd.DataFrame(new_rows)[columns]], ignore_index=True)
        # once the simulator has checked the limits, the hyperparameters stay: later rounds only
        # add runs, so the checked accuracy cannot jump with a new optimum of the likelihood
        reoptimise = self.L is None and len(self.train) >= REOPTIMISE_GROWTH * self.optimised_at
        options = self.rs.refit_options(optimize=reoptimise)
        self.rs = self.fit(self.train, **options)
        self.hyper = "fitted" if not options else ("re-optimised" if reoptimise else "kept")
        if reoptimise:
            self.optimised_at = len(self.train)


@dataclass(frozen=True)
class _Grids:
    """The check points, the candidates, and where they stand to each other in coded units."""

    check: list
    cands: list
    #: the candidates' coded coordinates (n_cands, n_others), for spreading a batch
    Xa: np.ndarray
    #: the check grid's spacing, coded
    step: float
    #: (n_cands, n_check): which check points are next to each candidate
    near: np.ndarray


def _grids(others, rf, extra_checks) -> _Grids:
    """The check grid (with ``extra_checks``) and the candidate grid of the module docstring."""
    check = list(rf.grid) + [dict(p) for p in extra_checks]
    cands = candidate_points(others, rf.grid_levels, check) if rf.grid_levels else []

    from doe.limit_jumps import coded

    Xc, Xa = coded(check, others), coded(cands, others)
    step = 2.0 / max(1, max(rf.grid_levels or (2,)) - 1)
    near = (np.linalg.norm(Xa[:, None, :] - Xc[None, :, :], axis=2) <= step * 1.01
            if cands else np.zeros((0, len(check)), bool))
    return _Grids(check, cands, Xa, step, near)


def _check_grid_limits(rs, an, rf, g: _Grids, solve):
    """The surrogate's limits this round on the check grid: ``(v, s, (vc, sc), uncertainty)``."""
    v, s, vcc, scc = _nominal_and_conservative(rs, an, g.check, rf.confidence)
    return v, s, (vcc, scc), _uncertainty(v, vcc, solve, an.side)


def _candidate_limits(rs, an, rf, g: _Grids, solve):
    """The surrogate's limits this round on the candidates: ``(va, sa, uncertainty)`` (:func:`_uncertainty`)."""
    va, sa, vca, _ = _nominal_and_conservative(rs, an, g.cands, rf.confidence)
    return va, sa, _uncertainty(va, vca, solve, an.side)


def _nominal_and_conservative(rs, an, points, confidence):
    """``(v, s, vc, sc)``: the nominal and the conservative limits and statuses at ``points``.

    The two scans run side by side, the conservative one in a second thread:
    each computes what it computes alone (they share only a GP's kept
    predictions of identical inputs, the same numbers either way), and the
    NumPy work of one overlaps the Python of the other.
    """
    if not points:
        return surrogate_limits(rs, an, points) * 2
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="refine-bound") as pool:
        bound = pool.submit(surrogate_limits, rs, an, points, confidence=confidence)
        v, s = surrogate_limits(rs, an, points)
        vc, sc = bound.result()
    return v, s, vc, sc


def _largest(unc_c, cand) -> float:
    """A round's ``max_rel_uncertainty``: the largest over the check grid and, when scanned, the candidates."""
    parts = [unc_c] + ([cand[2]] if cand is not None else [])
    return float(max(u.max(initial=0.0) for u in parts))


def _check_due(v, preds, g: _Grids, tolerance, uncertainty, full) -> bool:
    """Whether the simulator checks the grid now: the surrogate is sure of itself, or no round is left.

    Sure of itself: its nominal and conservative limits differ by at most
    :data:`UNCERTAINTY_FRACTION` of the tolerance, or its limits on the check
    grid moved by at most that since the previous round (settled).
    """
    settled = (bool(preds) and len(g.check) > 0 and float(np.max(relative_errors(v, preds[-1][0])))
               <= UNCERTAINTY_FRACTION * tolerance)
    return uncertainty <= UNCERTAINTY_FRACTION * tolerance or settled or full or not g.cands


def _round_row(rnd, added, check_runs, simulations, refine_runs, training_runs, hyper, uncertainty, L) -> dict:
    """One round's row of ``refine.csv``, its errors not yet known (NaN, -1)."""
    return {"round": rnd, "runs": added, "check_runs": check_runs, "simulations": simulations,
            "refine_runs": refine_runs, "training_runs": training_runs, "hyperparameters": hyper,
            "max_rel_uncertainty": uncertainty, "checked": L is not None,
            "max_rel_error": math.nan, "median_rel_error": math.nan,
            "points_above_tolerance": -1, "status_mismatches": -1, "stop": ""}


def _checked_errors(row, v, s, L, Ls, tolerance) -> tuple[np.ndarray, bool]:
    """The round's errors against the simulator's limits, written into ``row``; and whether they stop refinement.

    Refinement stops when every answer is of the simulator's kind (:func:`answers_agree`) and every
    check point is within :data:`STOP_FRACTION` of the tolerance.
    """
    err = relative_errors(v, L)
    row.update(max_rel_error=float(np.max(err)) if len(err) else 0.0,
               median_rel_error=float(np.median(err)) if len(err) else 0.0)
    mism = int(np.sum(~answers_agree(s, v, Ls, L, tolerance)))
    return err, mism == 0 and float(np.max(err, initial=0.0)) <= STOP_FRACTION * tolerance


def _scores(g: _Grids, unc_a, err, tolerance) -> np.ndarray:
    """Each candidate's score: its limit's uncertainty plus the excess error of the check points next to it.

    A check point counts against its neighbourhood by how far it is from the
    stopping rule's bound (:data:`STOP_FRACTION` of the tolerance), the one
    refinement goes on for; before the check, only the uncertainty counts.
    """
    excess = (np.zeros(len(g.check)) if err is None else
              np.where(np.isfinite(err), np.maximum(err - STOP_FRACTION * tolerance, 0.0), 1.0))
    return (unc_a + (g.near * excess[None, :]).max(axis=1)) if len(g.cands) else np.zeros(0)


def _choose_batch(plan, g: _Grids, others, solve, side, va, sa, score, keys, batch
                  ) -> tuple[list[dict], list[str]]:
    """Up to ``batch`` new runs, greedily by ``score``, each pick discounting its neighbours.

    A run is placed at its candidate's predicted limit (:func:`_contour_value`);
    a run already simulated (in ``keys``) or picked is passed over.
    """
    new_points, new_keys = [], []
    weight = np.ones(len(g.cands))
    for _ in range(batch):
        order = np.argsort(-(score * weight), kind="stable")
        pick = None
        for j in order:
            x = _contour_value(va[j], sa[j], solve, side)
            p = {f.parameter: float(g.cands[j][f.name]) for f in others}
            p[solve.parameter] = float(x)
            k = run_key(plan.fingerprint, p)
            if k not in keys and k not in new_keys:
                pick = j
                break
        if pick is None:
            break
        new_points.append(p)
        new_keys.append(k)
        d = np.linalg.norm(g.Xa - g.Xa[pick], axis=1)
        weight *= np.minimum(1.0, d / (2.0 * g.step))
    return new_points, new_keys


#: how far either side of a predicted jump a probe runs (coded), half the verification's offset
PROBE_OFFSET = 0.01


def _jump_probes(plan, r: _Rounds, err, most: int) -> tuple[list[dict], list[str]]:
    """Runs beside the predicted limit's jumps next to check points the simulator disagrees with.

    A check point beside a jump of the limit can sit between the simulator's jump and the
    surrogate's, on the other branch: runs at the candidates' predicted limits do not move the
    jump, which is set by where a bump of the response below the limit touches the target. So,
    once the simulator has checked, each jump (:func:`doe.limit_jumps.find_jumps`) within one
    check-grid step of a check point outside the stopping rule's bound gets two runs,
    :data:`PROBE_OFFSET` either side of it along its edge, at the inner branch's limit (the
    one nearer the feasible end): there the simulator says whether the bump reaches the target.
    At most ``most`` runs, the largest jumps first; none before the check.
    """
    from doe.limit_jumps import coded, find_jumps

    an, rf, g = r.an, r.rf, r.g
    if err is None or most < 2 or not r.others:
        return [], []
    bad = np.flatnonzero(~(np.nan_to_num(err, nan=np.inf) <= STOP_FRACTION * rf.tolerance))
    if not bad.size:
        return [], []
    jumps = find_jumps(r.rs, an, r.others, r.solve, rf.grid_levels, rf.tolerance)
    failing = coded([g.check[i] for i in bad], r.others)
    near = [j for j in sorted(jumps, key=lambda j: -j.size)
            if np.min(np.linalg.norm(failing - coded([j.point], r.others), axis=1)) <= g.step * 1.01]
    points, keys = [], []
    for j in near:
        f = next(x for x in r.others if x.name == j.factor)
        inner = min(j.below, j.above) if an.side == "upper" else max(j.below, j.above)
        for side in (-1, 1):
            x = j.point[j.factor] + side * PROBE_OFFSET * f.half_range
            if not f.low <= x <= f.high or len(points) + 1 > most:
                continue
            prm = {o.parameter: float(j.point[o.name]) for o in r.others}
            prm[f.parameter] = float(x)
            prm[r.solve.parameter] = float(min(max(inner, r.solve.low), r.solve.high))
            key = run_key(plan.fingerprint, prm)
            if key not in r.keys and key not in keys:
                points.append(prm)
                keys.append(key)
    return points, keys


def _training_rows(factors, responses, points, keys, stored) -> list[dict]:
    """The finished runs among ``points`` as training rows: factors (natural units) and ``responses``."""
    rows = []
    for p, k in zip(points, keys):
        run = stored[k]
        if run.status != "done":
            continue
        r = {f.name: p[f.parameter] for f in factors}
        for c in responses:
            r[c] = float(run.responses.get(c, math.nan))
        rows.append(r)
    return rows


def _judge_rounds(rows, preds, L, Ls, tolerance) -> None:
    """Fill each round's errors against the simulator's limits ``L`` (those before the check too)."""
    for row, (v, s) in zip(rows, preds):
        if not row["checked"]:
            err = relative_errors(v, L)
            row.update(max_rel_error=float(np.max(err)) if len(err) else 0.0,
                       median_rel_error=float(np.median(err)) if len(err) else 0.0)
        err = relative_errors(v, L)
        row["points_above_tolerance"] = int(np.sum(err > tolerance))
        row["status_mismatches"] = int(np.sum(~answers_agree(s, v, Ls, L, tolerance)))


def _limits_table(rs, an, rf, solve, check, last, L, Ls, conservative=None, origins=None) -> pd.DataFrame:
    """``limits.csv``: the refined surrogate's nominal and conservative limits against the simulator's.

    ``conservative``: ``(limits, statuses)`` of the conservative limits at ``check``, when the last
    round has them already (the same numbers: the same surrogate at the same points). ``origins``:
    the ``origin`` of each check point past the grid (default ``"verify"``).
    """
    vn, sn = last
    vcons, scons = (conservative if conservative is not None
                    else surrogate_limits(rs, an, check, confidence=rf.confidence))
    err = relative_errors(vn, L)
    table = pd.DataFrame([dict(p) for p in check])
    extra = len(check) - len(rf.grid)
    table["origin"] = ["grid"] * len(rf.grid) + (list(origins) if origins else ["verify"] * extra)
    table["nominal_limit"] = vn
    table["conservative_limit"] = vcons
    table["status"] = [str(x) for x in sn]
    table["conservative_status"] = [str(x) for x in scons]
    table["simulator_limit"] = L
    table["simulator_status"] = Ls
    table["rel_error"] = err
    table["simulator_tolerance"] = root_tolerance(rf, solve)
    table["confirmed"] = answers_agree(sn, vn, Ls, L, rf.tolerance) & (err <= rf.tolerance)
    return table


def _uncertainty(nominal, conservative, solve, side) -> np.ndarray:
    """|nominal - conservative limit| relative to the nominal one (the range's end when NaN)."""
    end = solve.low if side == "upper" else solve.high
    a = np.where(np.isnan(nominal), end, nominal)
    b = np.where(np.isnan(conservative), end, conservative)
    return np.abs(a - b) / np.maximum(np.abs(a), 1e-12 * (solve.high - solve.low))


def root_tolerance(rf, solve) -> float:
    """The simulator root finder's absolute tolerance on a limit [solve factor's unit].

    :data:`CHECK_XTOL` of ``tolerance`` relative to the smallest limit the range
    holds (its low end, or a thousandth of the range when that is 0), so that at
    every limit the simulator's own resolution is at most a twentieth of the
    tolerance it judges.
    """
    span = solve.high - solve.low
    smallest = max(min(abs(solve.low), abs(solve.high)), 1e-3 * span)
    return CHECK_XTOL * rf.tolerance * smallest


def _check(plan, sim, an, rf, solve, check, hints, known) -> list[dict]:
    """The simulator's limits on the check grid (those in ``known`` reused), warm-started."""
    span = solve.high - solve.low
    todo = [i for i, p in enumerate(check) if point_key(p) not in known]
    h = [float(hints[i]) for i in todo]
    # bracket +-tolerance/2 of the hint: inside it the hint is confirmed at once
    widths = [max(0.5 * rf.tolerance * abs(x), 1e-3 * span) / span if math.isfinite(x) else 0.0
              for x in h]
    found = iter(true_limits(plan, sim, [check[i] for i in todo], hints=h, hint_width=widths,
                             scan=CHECK_SCAN, xtol=root_tolerance(rf, solve) / span))
    return [known[point_key(p)] if point_key(p) in known else next(found) for p in check]


def _kind_of(status) -> str:
    """A status reduced to what the simulator can confirm: a limit, the whole range, or none."""
    s = str(status)
    if s in ("all_feasible", "high_feasible", "low_feasible"):
        return "all"
    if s == "none_feasible" or s.startswith("simulation failed"):
        return "none"
    return "inside"


def answers_agree(status, value, truth_status, truth, tolerance: float) -> np.ndarray:
    """Whether each of the surrogate's answers is of the simulator's kind (a limit, the whole range, none).

    A limit inside the range and "the whole range meets the target" are one answer
    read at the range's end: they agree when the two limits (the range's end for the
    whole range) are within ``tolerance`` of each other, so that a limit just inside
    the end is judged by its error like any other. A limit and no limit never agree.
    """
    a = np.array([_kind_of(x) for x in status], dtype=object)
    b = np.array([_kind_of(x) for x in truth_status], dtype=object)
    near_end = (np.isin(a, ["inside", "all"]) & np.isin(b, ["inside", "all"])
                & (relative_errors(value, truth) <= tolerance)) if len(a) else np.zeros(0, bool)
    return np.asarray((a == b) | near_end, dtype=bool)


def _contour_value(value, status, solve, side) -> float:
    """Where to simulate for one candidate: its predicted limit (an end when it has none)."""
    feasible_end, other_end = (solve.low, solve.high) if side == "upper" else (solve.high, solve.low)
    if value is None or not math.isfinite(float(value)):
        return feasible_end
    return min(max(float(value), solve.low), solve.high) if str(status) != "all_feasible" else other_end


