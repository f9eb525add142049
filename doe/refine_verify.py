"""Verifying a refined limit at fresh points, and ``doe run``'s refinement step that refines until it is verified.

The check grid drives the stopping rule, so a claim about the region rests on
points drawn afresh (:func:`fresh_points`) that no round trained on or stopped
at. A draw that fails joins the checks and refinement goes on
(:func:`run_refinement`, within the budget) before the next draw.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Mapping

import numpy as np
import pandas as pd

from doe.limits import point_key, surrogate_limits
from doe.refine import RefineResult, _check, _kind_of, answers_agree, refine, relative_errors, root_tolerance

if TYPE_CHECKING:
    from doe.campaign.simulation import SimulationService

#: the stream of the fresh verification points' generator beside ``[study] seed``
#: (the refinement's grids are deterministic; this keeps the draw apart from any other)
VERIFY_STREAM = 0x7E51F1ED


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


def jump_points(plan, rs) -> tuple[list[tuple[dict, int, int]], int]:
    """The points straddling up to ``[refine] verify_jumps`` jumps of ``rs``'s limit, and how many jumps it has.

    :func:`doe.limit_jumps.find_jumps` on the lattice of the check grid's levels
    and their midpoints, then
    :func:`doe.limit_jumps.straddling_points`: ``(point, jump number, side)``.
    """
    from doe.limit_jumps import find_jumps, straddling_points

    study, an, rf = plan.study, plan.study.analysis, plan.study.refine
    others = [f for f in study.factors if f.name != an.solve]
    if rf.verify_jumps <= 0 or not others:
        return [], 0
    jumps = find_jumps(rs, an, others, study.factor(an.solve), rf.grid_levels, rf.tolerance)
    return straddling_points(jumps, others, rf.verify_jumps), len(jumps)


def verify(plan, sim, rs, res: RefineResult, stream: int = 0) -> tuple[pd.DataFrame, dict, dict, pd.DataFrame]:
    """Check the refined limit at fresh points nobody trained on (``[refine] verify``) and beside its jumps.

    The simulator's first crossing is found at :func:`fresh_points` and at the
    points straddling the limit's jumps (:func:`jump_points`), warm-started at the
    refined limit, with the check grid's root tolerance. The check's record
    (:func:`surrogate.verification.summarise`) calibrates the safe limit on every
    point the simulator has checked (grid, fresh and beside the jumps) and states
    what the fresh points support about the region; the jumps' points, chosen by
    the surrogate and not at random, support their own statement
    (:func:`surrogate.verification.summarise_jumps`), and a point there out of the
    tolerance leaves the limit unverified.

    Returns
    -------
    (DataFrame, dict, dict, DataFrame)
        ``verify.csv``'s table, the surrogate's ``verification`` record, the
        simulator's limit at each point (:func:`doe.limits.point_key` -> row), and
        ``verify_jumps.csv``'s table.
    """
    from concurrent.futures import ThreadPoolExecutor

    from doe.limit_jumps import OFFSET
    from surrogate import verification as ver

    study, an, rf = plan.study, plan.study.analysis, plan.study.refine
    solve = study.factor(an.solve)
    others = [f.name for f in study.factors if f.name != an.solve]
    pts = fresh_points(study, rf.verify, stream)
    # the jumps are sought on the surrogate while the simulator checks the fresh points: the
    # simulations release the GIL, and neither needs the other
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="limit-jumps") as pool:
        sought = pool.submit(jump_points, plan, rs)
        v, s = surrogate_limits(rs, an, pts)
        truths = _check(plan, sim, an, rf, solve, pts, v, {}) if pts else []
        straddle, n_found = sought.result()
    jpts = [p for p, _, _ in straddle]
    vj, sj = surrogate_limits(rs, an, jpts)
    truths = truths + (_check(plan, sim, an, rf, solve, jpts, vj, {}) if jpts else [])
    res.keys.update(k for t in truths for k in t["keys"])
    L = np.array([t["true_limit"] for t in truths], dtype=float)
    Ls = [t["true_status"] for t in truths]
    n = len(pts)
    counted = np.array([_kind_of(x) == "inside" for x in Ls], dtype=bool)
    status_ok = answers_agree(np.concatenate([s, sj]), np.concatenate([v, vj]), Ls, L, rf.tolerance)
    jumps = None
    if rf.verify_jumps > 0 and others:
        jumps = ver.summarise_jumps(tolerance=rf.tolerance, nominal=vj, truth=L[n:], counted=counted[n:],
                                    status_ok=status_ok[n:], n_found=n_found,
                                    n_jumps=len({k for _, k, _ in straddle}), offset=OFFSET)
    grid = res.limits
    checked = np.concatenate([grid["simulator_limit"].to_numpy(float), L])
    record = ver.summarise(
        side=an.side, tolerance=rf.tolerance, nominal_fresh=v, truth_fresh=L[:n], counted=counted[:n],
        status_ok=status_ok[:n],
        nominal_checked=np.concatenate([grid["nominal_limit"].to_numpy(float), v, vj]),
        truth_checked=checked,
        resolution=_relative_resolution(rf, solve, checked),
        reached=res.stop == "tolerance",
        against=(f"the simulator's first crossing at {len(pts)} fresh Latin-hypercube points of "
                 f"{', '.join(others)} (seeded from [study] seed) and the {len(grid)}-point check grid"
                 + (f", and on both sides of {jumps['n_jumps']} jumps of the limit" if jumps and jumps["n_jumps"]
                    else "")),
        stop=res.stop, jumps=jumps)
    table = _points_table(pts, others, v, s, L[:n], Ls[:n], counted[:n], status_ok[:n], record, an, rf, solve)
    jtable = _points_table(jpts, others, vj, sj, L[n:], Ls[n:], counted[n:], status_ok[n:], record, an, rf, solve)
    jtable.insert(len(others), "jump", [k for _, k, _ in straddle])
    jtable.insert(len(others) + 1, "side", [d for _, _, d in straddle])
    return table, record, {point_key(p): t for p, t in zip(pts + jpts, truths)}, jtable


def _points_table(pts, others, v, s, L, Ls, counted, status_ok, record, an, rf, solve) -> pd.DataFrame:
    """The rows of ``verify.csv`` (or ``verify_jumps.csv``): each point's limits, the simulator's, the error."""
    from surrogate import verification as ver

    table = pd.DataFrame(pts, columns=others)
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
    return table


def _relative_resolution(rf, solve, truths) -> float:
    """The root tolerance relative to the smallest finite simulator limit (0 when none)."""
    t = np.abs(np.asarray(truths, float))
    t = t[np.isfinite(t) & (t > 0)]
    return float(root_tolerance(rf, solve) / t.min()) if t.size else 0.0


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

    res, fresh, jumps = _refine_and_verify(plan, sim, training, fit, seen_keys, known)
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
              write_csv(fresh, out / "verify.csv"), write_csv(jumps, out / "verify_jumps.csv")]
    for model, name in ((paper_rs, "surrogate_quadratic.json"), (rs, "surrogate.json")):
        with atomic_path(out / name) as tmp:
            model.save(tmp)
    files += [out / "surrogate_quadratic.json", out / "surrogate.json"]
    return res, files


#: most draws of fresh verification points: a failed draw's points join the checks and refinement
#: goes on (within the budget) before the next draw
MAX_VERIFY_DRAWS = 3


def _refine_and_verify(plan, sim, training, fit, seen_keys, known) -> tuple[RefineResult, pd.DataFrame, pd.DataFrame]:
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
    fresh, record, truths, jumps = verify(plan, sim, rs, res)
    extra: list[dict] = []
    origins: list[str] = []
    rounds = [res.rounds]
    used = int(res.rounds["refine_runs"].iloc[-1])
    draw = 1
    while (record["status"] != "verified" and draw < MAX_VERIFY_DRAWS and len(fresh)
           and used + rf.batch <= rf.budget):
        others = [f.name for f in plan.study.factors if f.name != plan.study.analysis.solve]
        extra += [{n: float(r[n]) for n in others} for t in (fresh, jumps) for _, r in t.iterrows()]
        origins += ["verify"] * len(fresh) + ["jump"] * len(jumps)
        res = refine(plan, sim, res.training, fit, res.keys, known={**res.truths, **truths},
                     extra_checks=extra, budget=rf.budget - used,
                     first_round=int(rounds[-1]["round"].iloc[-1]) + 1, extra_origins=origins)
        res.rounds["refine_runs"] += used
        rounds.append(res.rounds)
        used = int(res.rounds["refine_runs"].iloc[-1])
        rs = res.surrogate
        fresh, record, truths, jumps = verify(plan, sim, rs, res, stream=draw)
        draw += 1
    res.rounds = pd.concat(rounds, ignore_index=True)
    res.verification = {**record, "draws": draw}
    return res, fresh, jumps


def _plain(v):
    if isinstance(v, (np.floating, float)):
        return None if not math.isfinite(float(v)) else float(v)
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    return v
