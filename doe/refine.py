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
   discounting its neighbours so the batch spreads;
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

#: the stream of the fresh verification points' generator beside ``[study] seed``
#: (the refinement's grids are deterministic; this keeps the draw apart from any other)
VERIFY_STREAM = 0x7E51F1ED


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
        The refined surrogate's verification record (:func:`verify`), once made.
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
           first_round: int = 0) -> RefineResult:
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

    Returns
    -------
    RefineResult
    """
    study, an, rf = plan.study, plan.study.analysis, plan.study.refine
    solve = study.factor(an.solve)
    others = [f for f in study.factors if f.name != an.solve]
    check = list(rf.grid) + [dict(p) for p in extra_checks]
    budget = rf.budget if budget is None else int(budget)
    cands = candidate_points(others, rf.grid_levels, check) if rf.grid_levels else []
    keys = set(seen_keys)
    names = study.factor_names
    columns = names + [an.response] + [c for c in rf.components if c != an.response]
    train = training[columns].reset_index(drop=True)
    known = dict(known or {})

    # coded coordinates of the other factors, for neighbourhoods and spreading
    def coded(points):
        return np.array([[(p[f.name] - f.center) / f.half_range for f in others] for p in points])

    Xc, Xa = coded(check), coded(cands) if cands else np.zeros((0, len(others)))
    step = 2.0 / max(1, max(rf.grid_levels or (2,)) - 1)  # check-grid spacing, coded
    near = (np.linalg.norm(Xa[:, None, :] - Xc[None, :, :], axis=2) <= step * 1.01
            if cands else np.zeros((0, len(check)), bool))

    L: np.ndarray | None = None  # the simulator's limits on the check grid, once checked
    Ls: list = []
    truths: list = []
    rows, preds, refine_runs, rnd, stop, added = [], [], 0, first_round, "", 0
    rs = fit(train)
    optimised_at = len(train)
    # what the current surrogate's hyperparameters are (refine.csv): "optimised" by the first fit,
    # then "kept" or "re-optimised" (warm-started); "fitted" for a kind without any (the quadratic)
    hyper = "optimised" if rs.refit_options() else "fitted"
    while True:
        # the conservative limits first: their scans predict the mean and the standard deviation,
        # and the nominal scans at the same points reuse that mean (a GP keeps its last predictions)
        vca, _ = surrogate_limits(rs, an, cands, confidence=rf.confidence)
        vcc, _ = surrogate_limits(rs, an, check, confidence=rf.confidence)
        v, s = surrogate_limits(rs, an, check)
        va, sa = surrogate_limits(rs, an, cands)
        unc_a, unc_c = _uncertainty(va, vca, solve, an.side), _uncertainty(v, vcc, solve, an.side)
        uncertainty = float(max(unc_a.max(initial=0.0), unc_c.max(initial=0.0)))
        full = refine_runs + rf.batch > budget
        check_runs = 0
        # settled: the limits on the check grid moved by at most half the tolerance in a round
        settled = (bool(preds) and len(check) > 0 and float(np.max(relative_errors(v, preds[-1][0])))
                   <= UNCERTAINTY_FRACTION * rf.tolerance)
        if L is None and (uncertainty <= UNCERTAINTY_FRACTION * rf.tolerance or settled or full
                          or not cands):
            # the simulator check, once: warm-started at a surrogate that is already sure of
            # itself, so a bracket of +-tolerance/2 around its limit usually holds
            truths = _check(plan, sim, an, rf, solve, check, v, known)
            before = len(keys)
            for t in truths:
                keys.update(t["keys"])
            check_runs = len(keys) - before
            L = np.array([t["true_limit"] for t in truths])
            Ls = [t["true_status"] for t in truths]
        row = {"round": rnd, "runs": added, "check_runs": check_runs, "simulations": len(keys),
               "refine_runs": refine_runs, "training_runs": len(train), "hyperparameters": hyper,
               "max_rel_uncertainty": uncertainty, "checked": L is not None,
               "max_rel_error": math.nan, "median_rel_error": math.nan,
               "points_above_tolerance": -1, "status_mismatches": -1, "stop": ""}
        rows.append(row)
        preds.append((v, s))
        err = None
        if L is not None:
            err = relative_errors(v, L)
            row.update(max_rel_error=float(np.max(err)) if len(err) else 0.0,
                       median_rel_error=float(np.median(err)) if len(err) else 0.0)
            mism = int(sum(_kind_of(a) != _kind_of(b) for a, b in zip(s, Ls)))
            if mism == 0 and float(np.max(err, initial=0.0)) <= STOP_FRACTION * rf.tolerance:
                stop = "tolerance"
        if progress is not None:
            progress(rnd, row["max_rel_error"])
        if not stop and full:
            stop = "budget"
        elif not stop and not cands:
            stop = "no candidates"
        if stop:
            row["stop"] = stop
            break

        # -- choose the batch: uncertain limits, next to disagreeing checks, spread out
        # a check point counts against its neighbourhood by how far it is from the stopping rule's
        # bound (STOP_FRACTION of the tolerance), the one refinement goes on for
        excess = (np.zeros(len(check)) if err is None else
                  np.where(np.isfinite(err), np.maximum(err - STOP_FRACTION * rf.tolerance, 0.0), 1.0))
        score = (unc_a + (near * excess[None, :]).max(axis=1)) if len(cands) else np.zeros(0)
        new_points, new_keys = _choose_batch(plan, cands, others, solve, an.side, va, sa, score, Xa, step,
                                             keys, rf.batch)
        if not new_points:
            row["stop"] = stop = "no candidates"
            break
        last = rows[-1]["max_rel_error"]
        said = (f"error {100 * last:.2g} %" if math.isfinite(last)
                else f"uncertainty {100 * rows[-1]['max_rel_uncertainty']:.2g} %")  # before the check
        stored = sim.ensure(new_points, "refine", label=f"refine round {rnd + 1} ({said})")
        keys.update(new_keys)
        refine_runs += len(new_points)
        added = len(new_points)
        new_rows = _training_rows(study.factors, columns[len(names):], new_points, new_keys, stored)
        if new_rows:
            train = pd.concat([train, pd.DataFrame(new_rows)[columns]], ignore_index=True)
        # once the simulator has checked the limits, the hyperparameters stay: later rounds only
        # add runs, so the checked accuracy cannot jump with a new optimum of the likelihood
        reoptimise = L is None and len(train) >= REOPTIMISE_GROWTH * optimised_at
        options = rs.refit_options(optimize=reoptimise)
        rs = fit(train, **options)
        hyper = "fitted" if not options else ("re-optimised" if reoptimise else "kept")
        if reoptimise:
            optimised_at = len(train)
        rnd += 1

    if L is None:  # stopped for want of new runs before the check was due
        truths = _check(plan, sim, an, rf, solve, check, preds[-1][0], known)
        before = len(keys)
        for t in truths:
            keys.update(t["keys"])
        rows[-1].update(check_runs=len(keys) - before, simulations=len(keys), checked=True)
        L = np.array([t["true_limit"] for t in truths])
        Ls = [t["true_status"] for t in truths]
    _judge_rounds(rows, preds, L, Ls, rf.tolerance)
    table = _limits_table(rs, an, rf, solve, check, preds[-1], L, Ls)
    return RefineResult(rs, pd.DataFrame(rows), table, stop, keys, train,
                        {point_key(p): t for p, t in zip(check, truths)})


def _choose_batch(plan, cands, others, solve, side, va, sa, score, Xa, step, keys, batch
                  ) -> tuple[list[dict], list[str]]:
    """Up to ``batch`` new runs, greedily by ``score``, each pick discounting its neighbours.

    A run is placed at its candidate's predicted limit (:func:`_contour_value`);
    a run already simulated (in ``keys``) or picked is passed over.
    """
    new_points, new_keys = [], []
    weight = np.ones(len(cands))
    for _ in range(batch):
        order = np.argsort(-(score * weight), kind="stable")
        pick = None
        for j in order:
            x = _contour_value(va[j], sa[j], solve, side)
            p = {f.parameter: float(cands[j][f.name]) for f in others}
            p[solve.parameter] = float(x)
            k = run_key(plan.fingerprint, p)
            if k not in keys and k not in new_keys:
                pick = j
                break
        if pick is None:
            break
        new_points.append(p)
        new_keys.append(k)
        d = np.linalg.norm(Xa - Xa[pick], axis=1)
        weight *= np.minimum(1.0, d / (2.0 * step))
    return new_points, new_keys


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
        row["status_mismatches"] = int(sum(_kind_of(a) != _kind_of(b) for a, b in zip(s, Ls)))


def _limits_table(rs, an, rf, solve, check, last, L, Ls) -> pd.DataFrame:
    """``limits.csv``: the refined surrogate's nominal and conservative limits against the simulator's."""
    vn, sn = last
    vcons, scons = surrogate_limits(rs, an, check, confidence=rf.confidence)
    err = relative_errors(vn, L)
    table = pd.DataFrame([dict(p) for p in check])
    table["origin"] = ["grid"] * len(rf.grid) + ["verify"] * (len(check) - len(rf.grid))
    table["nominal_limit"] = vn
    table["conservative_limit"] = vcons
    table["status"] = [str(x) for x in sn]
    table["conservative_status"] = [str(x) for x in scons]
    table["simulator_limit"] = L
    table["simulator_status"] = Ls
    table["rel_error"] = err
    table["simulator_tolerance"] = root_tolerance(rf, solve)
    table["confirmed"] = [bool(e <= rf.tolerance and _kind_of(a) == _kind_of(b))
                          for e, a, b in zip(err, sn, Ls)]
    return table


def fresh_points(study, n: int, stream: int = 0) -> list[dict[str, float]]:
    """``n`` space-filling points of the other factors, drawn afresh from the study's seed.

    A Latin hypercube (scipy.stats.qmc) over the design ranges of the factors
    other than ``[analysis] solve``, seeded from ``[study] seed`` and a constant
    of its own, so that they are the same on every run of the study and share
    nothing with the refinement's grids; ``stream`` numbers successive draws.
    """
    from scipy.stats import qmc

    others = [f for f in study.factors if f.name != study.analysis.solve]
    if n <= 0 or not others:
        return []
    rng = np.random.default_rng([int(study.seed), VERIFY_STREAM, int(stream)])
    u = qmc.LatinHypercube(d=len(others), rng=rng).random(n)
    return [{f.name: float(f.low + x * (f.high - f.low)) for f, x in zip(others, row)} for row in u]


def verify(plan, sim, rs, res: RefineResult, stream: int = 0) -> tuple[pd.DataFrame, dict, dict]:
    """Check the refined limit at fresh points nobody trained on (``[refine] verify``).

    The simulator's first crossing is found at :func:`fresh_points`, warm-started
    at the refined limit, with the check grid's root tolerance. The check's
    record (:func:`surrogate.verification.summarise`) calibrates the safe limit
    on every point the simulator has checked (grid and fresh) and states what the
    fresh points support about the region.

    Returns
    -------
    (DataFrame, dict, dict)
        ``verify.csv``'s table, the surrogate's ``verification`` record, and the
        simulator's limit at each point (:func:`doe.limits.point_key` -> row).
    """
    from surrogate import verification as ver

    study, an, rf = plan.study, plan.study.analysis, plan.study.refine
    solve = study.factor(an.solve)
    pts = fresh_points(study, rf.verify, stream)
    v, s = surrogate_limits(rs, an, pts)
    truths = _check(plan, sim, an, rf, solve, pts, v, {}) if pts else []
    res.keys.update(k for t in truths for k in t["keys"])
    L = np.array([t["true_limit"] for t in truths], dtype=float)
    Ls = [t["true_status"] for t in truths]
    counted = np.array([_kind_of(x) == "inside" for x in Ls], dtype=bool)
    status_ok = np.array([_kind_of(a) == _kind_of(b) for a, b in zip(s, Ls)], dtype=bool)
    grid = res.limits
    record = ver.summarise(
        side=an.side, tolerance=rf.tolerance, nominal_fresh=v, truth_fresh=L, counted=counted,
        status_ok=status_ok,
        nominal_checked=np.concatenate([grid["nominal_limit"].to_numpy(float), v]),
        truth_checked=np.concatenate([grid["simulator_limit"].to_numpy(float), L]),
        resolution=_relative_resolution(rf, solve, np.concatenate([grid["simulator_limit"].to_numpy(float), L])),
        reached=res.stop == "tolerance",
        against=(f"the simulator's first crossing at {len(pts)} fresh Latin-hypercube points of "
                 f"{', '.join(f.name for f in study.factors if f.name != an.solve)} (seeded from "
                 f"[study] seed) and the {len(grid)}-point check grid"),
        stop=res.stop)
    table = pd.DataFrame(pts, columns=[f.name for f in study.factors if f.name != an.solve])
    table["nominal_limit"] = v
    table["safe_limit"] = np.where(np.isfinite(v), ver.safe_value(np.nan_to_num(v), record["safe_margin"],
                                                                  an.side), np.nan)
    table["status"] = [str(x) for x in s]
    table["simulator_limit"] = L
    table["simulator_status"] = Ls
    table["rel_error"] = relative_errors(v, L) if len(pts) else np.zeros(0)
    table["signed_rel_error"] = ver.signed_errors(v, L, an.side)
    table["counted"] = counted
    # an all-feasible point is right when the surrogate says so too: its answer is the range's end
    table["within_tolerance"] = status_ok & (~counted | (table["rel_error"].to_numpy() <= rf.tolerance))
    table["safe_is_safe"] = ~(ver.signed_errors(table["safe_limit"].to_numpy(float), L, an.side) > 0)
    table["simulator_tolerance"] = root_tolerance(rf, solve)
    return table, record, {point_key(p): t for p, t in zip(pts, truths)}


def _relative_resolution(rf, solve, truths) -> float:
    """The root tolerance relative to the smallest finite simulator limit (0 when none)."""
    t = np.abs(np.asarray(truths, float))
    t = t[np.isfinite(t) & (t > 0)]
    return float(root_tolerance(rf, solve) / t.min()) if t.size else 0.0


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


def _contour_value(value, status, solve, side) -> float:
    """Where to simulate for one candidate: its predicted limit (an end when it has none)."""
    feasible_end, other_end = (solve.low, solve.high) if side == "upper" else (solve.high, solve.low)
    if value is None or not math.isfinite(float(value)):
        return feasible_end
    return min(max(float(value), solve.low), solve.high) if str(status) != "all_feasible" else other_end


def run_refinement(plan, sim: SimulationService, paper_rs, design_done: pd.DataFrame, validation_done, fit_kw: dict,
                   out, seen_keys: set, known: Mapping | None = None):
    """``doe run``'s refinement step: refine, check the paper's quadratic, write the tables.

    The simulator's limits found by refinement on its check grid are reused by
    the paper's quadratic's ``[analysis] limit_checks`` (the same points by
    default), so they are simulated once, warm-started at the refined limit.
    Writes ``refine.csv``, ``limits.csv``, ``limit_check.csv`` (the paper's
    quadratic against the simulator), ``surrogate.json`` (the refined
    surrogate: what ``surrogate.load`` of the folder gives) and
    ``surrogate_quadratic.json`` (the paper's quadratic on the design runs).

    Returns
    -------
    (RefineResult, list of Path)
    """
    from pathlib import Path

    from doe.folder.atomic import atomic_path, write_csv
    from doe.limits import grid_verification, limit_checks

    out = Path(out)
    study, an, rf = plan.study, plan.study.analysis, plan.study.refine
    names = study.factor_names
    columns = names + [an.response] + list(rf.components)
    parts = [design_done[columns]]
    if validation_done is not None and len(validation_done):
        parts.append(validation_done[columns])
    training = pd.concat(parts, ignore_index=True)

    import surrogate

    def fit(table, **options):
        return surrogate.fit(table, names, an.response, kind=rf.kind, **fit_kw,
                             **{**rf.fit_options(), **options})

    res, fresh = _refine_and_verify(plan, sim, training, fit, seen_keys, known)
    files = []
    if an.limit_checks:
        checks = limit_checks(plan, sim, paper_rs, known={**dict(known or {}), **res.truths})
        paper_rs.limit_check = checks
        paper_rs.verification = grid_verification(plan, checks, rf.tolerance)
        files.append(write_csv(pd.DataFrame(checks), out / "limit_check.csv"))
    rs = res.surrogate
    rs.limit_check = [{k: _plain(v) for k, v in r.items()} for r in res.limits.to_dict("records")]
    rs.verification = res.verification
    files += [write_csv(res.rounds, out / "refine.csv"), write_csv(res.limits, out / "limits.csv"),
              write_csv(fresh, out / "verify.csv")]
    for model, name in ((paper_rs, "surrogate_quadratic.json"), (rs, "surrogate.json")):
        with atomic_path(out / name) as tmp:
            model.save(tmp)
    files += [out / "surrogate_quadratic.json", out / "surrogate.json"]
    return res, files


#: most draws of fresh verification points: a failed draw's points join the checks and refinement
#: goes on (within the budget) before the next draw
MAX_VERIFY_DRAWS = 3


def _refine_and_verify(plan, sim, training, fit, seen_keys, known) -> tuple[RefineResult, pd.DataFrame]:
    """Refine to the tolerance on the checks, then verify at fresh points; repeat while it fails.

    A draw of fresh points that finds the limit outside the tolerance is no longer
    fresh: its points join the check points (their simulator limits known), and
    refinement goes on from the runs it has, within what is left of the budget. The
    next draw is new (another stream of the study's seed), so the claim rests on
    points that never drove the stopping rule.
    """
    rf = plan.study.refine
    res = refine(plan, sim, training, fit, seen_keys, known=known)
    rs = res.surrogate
    fresh, record, truths = verify(plan, sim, rs, res)
    extra: list[dict] = []
    rounds = [res.rounds]
    used = int(res.rounds["refine_runs"].iloc[-1])
    draw = 1
    while (record["status"] != "verified" and draw < MAX_VERIFY_DRAWS and len(fresh)
           and used + rf.batch <= rf.budget):
        others = [f.name for f in plan.study.factors if f.name != plan.study.analysis.solve]
        extra += [{n: float(r[n]) for n in others} for _, r in fresh.iterrows()]
        res = refine(plan, sim, res.training, fit, res.keys, known={**res.truths, **truths},
                     extra_checks=extra, budget=rf.budget - used,
                     first_round=int(rounds[-1]["round"].iloc[-1]) + 1)
        res.rounds["refine_runs"] += used
        rounds.append(res.rounds)
        used = int(res.rounds["refine_runs"].iloc[-1])
        rs = res.surrogate
        fresh, record, truths = verify(plan, sim, rs, res, stream=draw)
        draw += 1
    res.rounds = pd.concat(rounds, ignore_index=True)
    res.verification = {**record, "draws": draw}
    return res, fresh


def _plain(v):
    if isinstance(v, (np.floating, float)):
        return None if not math.isfinite(float(v)) else float(v)
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    return v
