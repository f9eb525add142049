"""The fit step: the surrogate, its validation, the limit check or the refinement, the other responses.

:func:`fit_all` fits ``[analysis] surrogate`` to the finished design runs,
validates it on the validation runs, and then either checks its limits
against the simulator's (``[analysis] limit_checks``) or, with ``[refine]``,
refines it against the simulator (:func:`doe.refine_verify.run_refinement`: the
refined surrogate becomes ``surrogate.json``, the paper's quadratic
``surrogate_quadratic.json``). Each response a ``[[constraints]]`` or
``[[desirability]]`` table names gets its own ``surrogate_<response>.json``.
Every run it needs comes from the :class:`~doe.campaign.simulation.SimulationService`.
"""

from __future__ import annotations

import time
from pathlib import Path

import pandas as pd

from doe.campaign.plan import Plan
from doe.campaign.simulation import SimulationService
from doe.design import points_for_model
from doe.folder.atomic import atomic_path, safe_child, write_csv
from doe.limits import grid_verification, limit_checks


def fit_common(plan: Plan, study_hash: str) -> dict:
    """The ``surrogate.fit`` options every surrogate of the study shares (coding, units, question)."""
    study, an = plan.study, plan.study.analysis
    unit = plan.backend.responses.get(an.response, "")
    # the study's question travels with every surrogate.json: doe limit/window/optimum default to it
    question = None if an.solve is None else dict(target=an.target, side=an.side, solve=an.solve,
                                                  response=an.response, unit=unit,
                                                  tune=an.tune if an.tune != an.solve else None)
    return dict(coding={f.name: (f.low, f.high) for f in study.factors},
                units={f.name: f.units for f in study.factors},
                response_unit=unit, study_hash=study_hash, question=question)


#: ``surrogate.fit`` counts every run by default, as R rsm does for lab data. A study's model is a
#: deterministic simulation: a repeated run is the same run, and counted twice it doubles that
#: point's weight and fakes a pure-error degree of freedom, so the quadratic of a study counts
#: identical runs once (docs/surrogate.md, "Identical deterministic runs").
DETERMINISTIC = {"collapse_replicates": True}


def replicate_rule(kind: str) -> dict:
    """The options that make a fit of ``kind`` count identical deterministic runs once (``{}``: none)."""
    return dict(DETERMINISTIC) if kind == "quadratic" else {}


def replicate_note(rs) -> str:
    """``doe run``'s note on the replicate rule its quadratic was fitted with (and what it dropped)."""
    collapsed = rs.stats.get("collapsed_replicates")
    if not collapsed:
        return "fit counts identical runs once (a deterministic model): none repeated"
    pairs = ", ".join(f"run {a} = run {b}" for a, b in list(collapsed["dropped"].items())[:6])
    return (f"fit counts identical runs once (a deterministic model): {len(collapsed['dropped'])} "
            f"dropped ({pairs})")


def fit_primary(plan: Plan, done: pd.DataFrame, common: dict):
    """``[analysis] surrogate`` fitted to the finished design runs."""
    import surrogate

    study, an = plan.study, plan.study.analysis
    names = study.factor_names
    if an.surrogate == "quadratic":
        return surrogate.fit(done, names, an.response, model=an.model, **common, **DETERMINISTIC,
                             **({"block": "block"} if "block" in done.columns else {}))
    if an.surrogate == "maximum":  # the components the model declares (checked at load)
        return surrogate.fit(done, names, an.response, kind="maximum",
                             components=list(plan.backend.maxima[an.response]), **common)
    return surrogate.fit(done, names, an.response, kind=an.surrogate, **common)


def fit_all(plan: Plan, sim: SimulationService, results: pd.DataFrame, validation: pd.DataFrame | None,
            study_hash: str, out: Path, notes: list, phases: dict):
    """Fit, validate, check or refine, and save (see the module docstring).

    Returns
    -------
    (Surrogate, list of Path)
        The surrogate of ``surrogate.json`` and every file written.

    Raises
    ------
    surrogate.SurrogateError
        No surrogate can be fitted to the finished runs.
    """
    study, an = plan.study, plan.study.analysis
    names = study.factor_names
    done = results[results.status == "done"]
    left_out = results.run_id[results.status != "done"].tolist()
    if left_out:
        notes.append(f"fit leaves out failed runs {left_out}")
    common = fit_common(plan, study_hash)
    rs = fit_primary(plan, done, common)
    if an.surrogate == "quadratic":
        notes.append(replicate_note(rs))
    vdone = None
    if validation is not None:
        vdone = validation[validation.status == "done"]
        rs.validate(vdone)
    files = []
    t = time.perf_counter()
    if an.limit_checks and study.refine is None:
        checks = limit_checks(plan, sim, rs)
        rs.limit_check = checks
        rs.verification = grid_verification(plan, checks)
        files.append(write_csv(pd.DataFrame(checks), out / "limit_check.csv"))
    phases["limit_check"] = time.perf_counter() - t
    files.extend(fit_other_responses(plan, done, validation, study_hash, out))
    if study.refine is None:
        with atomic_path(out / "surrogate.json") as tmp:
            rs.save(tmp)
        files.append(out / "surrogate.json")
        return rs, files
    # [refine]: surrogate.json becomes the refined surrogate, the paper's quadratic is kept
    from doe.refine_verify import run_refinement

    t = time.perf_counter()
    seen = set(sim.keys(points_for_model(done[names], study.factors)))
    if vdone is not None:
        seen |= set(sim.keys(points_for_model(vdone[names], study.factors)))
    # the limit checks of the paper's quadratic run after refinement, on the simulator limits it
    # found (warm-started at the refined limit, so far fewer runs than at the quadratic's)
    res, more = run_refinement(plan, sim, rs, done, vdone, {**common, **replicate_rule(study.refine.kind)},
                               out, seen)
    files.extend(more)
    notes.append(f"refinement ({study.refine.kind}) stopped at the {res.stop}: max relative "
                 f"limit error {res.rounds.max_rel_error.iloc[-1]:.3g} on "
                 f"{len(res.limits)} check points after {res.rounds.refine_runs.iloc[-1]} new runs")
    from surrogate.verification import statement

    notes.append(f"headline surrogate.json {statement(res.verification)}")
    phases["refine"] = time.perf_counter() - t
    return res.surrogate, files


def other_responses(study) -> list[str]:
    """The responses ``[[constraints]]`` / ``[[desirability]]`` name besides ``[analysis] response``."""
    wanted = [c["response"] for c in (*study.constraints, *study.desirability)]
    return [r for r in dict.fromkeys(wanted) if r != study.analysis.response]


def fit_other_responses(plan: Plan, done: pd.DataFrame, validation, study_hash: str, out: Path) -> list:
    """``surrogate_<response>.json`` for each of :func:`other_responses`.

    Fitted like the primary surrogate (same coding, model order and blocks);
    the report's several-responses section loads them (``surrogate*.json``).
    """
    import surrogate

    study = plan.study
    files = []
    for r in other_responses(study):
        rs = surrogate.fit(done, study.factor_names, r,
                           coding={f.name: (f.low, f.high) for f in study.factors},
                           units={f.name: f.units for f in study.factors},
                           response_unit=plan.backend.responses.get(r, ""),
                           study_hash=study_hash, model=study.analysis.model, **DETERMINISTIC,
                           **({"block": "block"} if "block" in done.columns else {}))
        if validation is not None:
            rs.validate(validation[validation.status == "done"])
        path = safe_child(out, f"surrogate_{r}", ".json")
        with atomic_path(path) as tmp:
            rs.save(tmp)
        files.append(path)
    return files
