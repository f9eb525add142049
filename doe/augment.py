"""Augmenting a finished study: new design runs in the same folder (``doe augment``).

A finished folder's design grows by runs that pyDOE3 or a documented rule
builds from the design as it stands (coded units, :mod:`doe.design`):

``axial``
    The 2k axial points (+-alpha on each axis) that make a two-level factorial
    a central composite design (pyDOE3 ``star``). The design must be a two-level
    factorial (every run at +-1, or a centre point, and all 2^k corners present).
    ``alpha`` is ``"rotatable"`` (default: (n_f)^(1/4) with n_f the 2^k corners,
    pyDOE3's rule), ``"faced"`` (1) or a number > 0.
``foldover``
    pyDOE3 ``fold`` of the design's two-level runs (every factor at +-1): each
    sign reversed. Folded runs already in the design are not added again; a
    full factorial is its own foldover and is refused.
``center`` or ``center:N`` (also spelt ``centre``)
    N centre points (default 1; a deterministic simulator repeats the centre
    exactly, so the store simulates it once and the fit counts it once).
``lhs:N``
    A Latin hypercube of N runs over the coded box [-1, 1]^k (pyDOE3 ``lhs``),
    seeded by ``numpy.random.SeedSequence([seed, 0xA06, i])``: ``seed`` the
    study's, ``i`` the augmentation's position (1 for the first).

Runs are numbered on from the last run of the folder: ``design.csv`` and
``results.csv`` gain a column ``augment`` naming what added each run
(``design`` for the study's own runs). The augmentations are part of the
study as recorded (``study.json``'s ``design.augment``: each one's rule, its
resolved parameters and its ``run_id`` range) and of the study hash, so a
later ``doe run`` of the plain study in the folder removes the augmented
outputs and the store keeps every simulated run for reuse. Only the new runs
are simulated (the store holds the rest), the surrogate is fitted again on the
whole design and the report rebuilt.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from doe.designs._base import DesignSpec
from doe.errors import HobmError

#: The augmentations ``--add`` takes.
RULES = ("axial", "foldover", "center", "lhs")
#: Other spellings ``--add`` accepts for a rule; the record keeps the rule's name (and the study hash).
SPELLINGS = {"centre": "center"}
#: A design fits its model poorly when the scaled prediction variance N Var(y^)/sigma^2 somewhere in the
#: coded box exceeds this many times the number of terms. CCDs and Box-Behnken designs with a centre
#: run stay within about 2, Latin hypercubes of 2p-3p runs within about 30 (at the corners they leave
#: empty); a rotatable CCD without its centre reaches 120 for 3 factors.
POOR_FIT_RATIO = 50.0
#: Offset of the LHS augmentation's seed sequence (after the study seed).
LHS_SEED_OFFSET = 0xA06
#: Column of design.csv / results.csv naming what added each run.
COLUMN = "augment"
#: Decimals coded values are compared at (a folded run already in the design).
_DECIMALS = 9


class AugmentError(HobmError):
    """An augmentation that cannot be built for this folder or design."""


@dataclass(frozen=True)
class AugmentedDesign(DesignSpec):
    """A study's ``[design]`` plus the augmentations added to it (in order).

    ``type`` and ``options`` are the study's own design (made by its plug-in);
    ``augment`` holds one dict per augmentation: ``add`` (the rule), its
    resolved parameters and ``runs`` (first and last ``run_id``).
    """

    augment: tuple = ()

    def record(self) -> dict[str, Any]:
        return {**super().record(), "augment": [dict(a) for a in self.augment]}


def parse_add(text: str, alpha=None) -> dict[str, Any]:
    """``--add`` (and ``--alpha``) as an augmentation record without its run range.

    Raises
    ------
    AugmentError
        An unknown rule or a bad count or alpha.
    """
    rule, _, arg = str(text).strip().partition(":")
    rule = SPELLINGS.get(rule, rule)
    if rule not in RULES:
        raise AugmentError(f"--add: found {text!r}; allowed: axial, foldover, center[:N] (or centre[:N]), lhs:N")
    if alpha is not None and rule != "axial":
        raise AugmentError(f"--alpha: only --add axial takes an alpha, found --add {text}")
    if rule in ("axial", "foldover"):
        if arg:
            raise AugmentError(f"--add: {rule} takes no count, found {text!r}")
        if rule == "foldover":
            return {"add": "foldover"}
        return {"add": "axial", "alpha": _alpha(alpha)}
    if not arg and rule == "center":
        return {"add": "center", "n": 1}
    try:
        n = int(arg)
    except ValueError:
        n = 0
    if n < 1 or str(n) != arg.strip():
        raise AugmentError(f"--add: {rule}:N needs a whole number N >= 1, found {text!r}")
    return {"add": rule, "n": n}


def _alpha(alpha):
    if alpha is None or alpha == "rotatable":
        return "rotatable"
    if alpha == "faced":
        return "faced"
    try:
        a = float(alpha)
    except (TypeError, ValueError):
        a = math.nan
    if not (math.isfinite(a) and a > 0):
        raise AugmentError(f"--alpha: found {alpha!r}; allowed: rotatable, faced or a number > 0")
    return a


def new_runs(aug: dict, coded: np.ndarray, seed: int, position: int) -> tuple[np.ndarray, dict]:
    """Coded rows an augmentation adds to the design ``coded`` and its resolved record.

    Parameters
    ----------
    aug : dict
        :func:`parse_add`'s record.
    coded : ndarray of shape (n_runs, k)
        The design so far, coded units.
    seed : int
        The study seed.
    position : int
        The augmentation's place in the folder's sequence (1 for the first).

    Returns
    -------
    rows : ndarray of shape (n_new, k)
    record : dict
        ``aug`` with what was resolved (alpha as a number).
    """
    import pyDOE3

    coded = np.asarray(coded, dtype=float)
    k = coded.shape[1]
    rule = SPELLINGS.get(aug["add"], aug["add"])
    if rule == "axial":
        _check_two_level_factorial(coded)
        a = aug["alpha"]
        if isinstance(a, str):
            # pyDOE3's rules: rotatable (2^k)^(1/4), faced 1
            rows, value = pyDOE3.doe_star.star(k, alpha=a)
        else:
            rows, _ = pyDOE3.doe_star.star(k, alpha="faced")
            rows, value = rows * a, a
        return np.asarray(rows, dtype=float), {**aug, "alpha": float(value)}
    if rule == "foldover":
        two = coded[np.all(np.abs(coded) == 1.0, axis=1)]
        if not len(two):
            raise AugmentError("--add foldover: the design has no two-level runs (every factor at "
                               "low or high) to fold")
        if any(len(np.unique(two[:, j])) != 2 for j in range(k)):
            raise AugmentError("--add foldover: pyDOE3's fold needs both levels of every factor "
                               "among the two-level runs")
        folded = pyDOE3.fold(two)[len(two):]
        seen = {tuple(r) for r in np.round(coded, _DECIMALS)}
        rows, keep = [], set()
        for r in folded:
            t = tuple(np.round(r, _DECIMALS))
            if t not in seen and t not in keep:
                keep.add(t)
                rows.append(r)
        if not rows:
            raise AugmentError("--add foldover: every folded run is already in the design "
                               "(a full factorial is its own foldover)")
        return np.asarray(rows, dtype=float), dict(aug)
    if rule == "center":
        return np.zeros((aug["n"], k)), dict(aug)
    # lhs:N over the coded box, its own seed sequence per augmentation
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), LHS_SEED_OFFSET, int(position)]))
    unit = pyDOE3.lhs(k, samples=aug["n"], seed=rng)
    return 2.0 * np.asarray(unit, dtype=float) - 1.0, {**aug, "seed": [int(seed), LHS_SEED_OFFSET, int(position)]}


class AugmentWarning(UserWarning):
    """An augmented design that is legal but cannot fit the model it names well."""


def fit_warning(coded: np.ndarray, model: str, factors: list[str]) -> str | None:
    """Why the design ``coded`` cannot fit the ``model`` order well, in words; None when it can.

    The fit counts identical deterministic runs once, so the distinct runs are
    judged. The measure is the scaled prediction variance ``N x'(X'X)^-1 x`` of
    the model's terms over a grid of the coded box [-1, 1]^k (5 levels per
    factor up to 4 factors, else 3): it depends on the design alone, and a
    design that leaves a region of the box unsupported (a rotatable CCD without
    a centre point: about 1200 at the centre for 3 factors, against 15 with one
    centre run) predicts there from extrapolated curvature.
    """
    import itertools

    from surrogate._polynomial import design_matrix, model_exponents

    runs = np.unique(np.round(np.asarray(coded, dtype=float), _DECIMALS), axis=0)
    k = runs.shape[1]
    exps = model_exponents(k, model)
    p = len(exps)
    what = "a quadratic" if model == "quadratic" else f"the {model} model"
    if len(runs) <= p:
        return (f"{len(runs)} distinct runs cannot fit {what} of {p} terms with a residual degree of "
                f"freedom; it needs at least {p + 1 - len(runs)} more distinct runs")
    X = design_matrix(runs, exps)
    if np.linalg.matrix_rank(X) < p:
        return (f"the design cannot separate the {p} terms of {what} (its model matrix has rank "
                f"{np.linalg.matrix_rank(X)}); add runs at other levels (--add centre or --add lhs:N)")
    levels = np.linspace(-1.0, 1.0, 5 if k <= 4 else 3)
    grid = np.array(list(itertools.product(levels, repeat=k)))
    G = design_matrix(grid, exps)
    inv = np.linalg.pinv(X.T @ X)
    spv = len(runs) * np.einsum("ij,jk,ik->i", G, inv, G)
    worst = int(np.argmax(spv))
    if spv[worst] <= POOR_FIT_RATIO * p:
        return None
    at = grid[worst]
    centre = bool(np.all(at == 0.0))
    where = ("at the centre of the design range" if centre else
             "at coded " + ", ".join(f"{f} = {v:g}" for f, v in zip(factors, at)))
    has_centre = bool(np.any(np.all(runs == 0.0, axis=1)))
    advice = ("add a centre run (--add centre)" if centre and not has_centre
              else "add runs near there (e.g. --add lhs:N)")
    return (f"the design cannot fit {what} well {where}: its scaled prediction variance there is "
            f"{spv[worst]:.3g}, {spv[worst] / p:.3g} times the {p} terms (a CCD with a centre run stays "
            f"within about 2), so predictions there rest on extrapolated curvature; {advice}")


def added_runs(aug: dict, coded: np.ndarray) -> int:
    """How many runs :func:`new_runs` adds to ``coded`` at most, without making them."""
    coded = np.asarray(coded, dtype=float)
    if aug["add"] == "axial":
        return 2 * coded.shape[1]
    if aug["add"] == "foldover":
        return int(np.all(np.abs(coded) == 1.0, axis=1).sum())
    return int(aug["n"])


def _check_two_level_factorial(coded: np.ndarray) -> None:
    """Refuse a design that is not a two-level factorial (its other runs must be centre points)."""
    k = coded.shape[1]
    corner = np.all(np.isclose(np.abs(coded), 1.0), axis=1)
    centre = np.all(np.isclose(coded, 0.0), axis=1)
    unique = {tuple(np.sign(r).astype(int)) for r in coded[corner]}
    if not np.all(corner | centre) or len(unique) != 2**k:
        raise AugmentError(
            "--add axial: the design is not a two-level factorial (every run at low or high, "
            f"all {2**k} corners, or a centre point); axial points complete only such a design into a CCD")


def _coded_of(table: pd.DataFrame, factors) -> np.ndarray:
    return table[[f"{f.name}_coded" for f in factors]].to_numpy(dtype=float)


def augmented_plan(plan, history: list[dict], model: str | None = None):
    """The study's plan with the augmentations of ``history`` added (nothing written).

    ``history`` are records as :func:`new_runs` returns them (``runs`` is set
    here); ``model`` replaces ``[analysis] model`` (the order fitted to the
    augmented design). Returns the new :class:`doe.campaign.plan.Plan` and the completed records.
    """
    from doe.design import check_domain, design_table, to_natural
    from doe.campaign.plan import Plan

    study = plan.study
    factors = study.factors
    coded = plan.coded.to_numpy(dtype=float)
    labels = ["design"] * len(coded)
    done = []
    for i, aug in enumerate(history, 1):
        base = {k: v for k, v in aug.items() if k not in ("runs", "seed")}
        if base.get("add") == "axial":
            base["alpha"] = aug["alpha"] if aug.get("alpha") in (None, "rotatable", "faced") else float(aug["alpha"])
        # counted before a row is made: lhs:1000000000 would not fit in memory
        total = len(coded) + added_runs(base, coded)
        if total > study.execution.max_runs:
            raise AugmentError(f"--add {_label(base)}: the design would have {total:,} runs, more than "
                               f"[execution] max_runs = {study.execution.max_runs:,} of {study.path}; "
                               "add fewer runs (or raise max_runs)")
        rows, rec = new_runs(base, coded, study.seed, i)
        rec["runs"] = [len(coded) + 1, len(coded) + len(rows)]
        coded = np.vstack([coded, rows]) + 0.0
        labels += [_label(rec)] * len(rows)
        done.append(rec)
    coded_df = pd.DataFrame(coded, columns=study.factor_names)
    natural = to_natural(coded_df, factors)
    check_domain(natural, factors, plan.backend.parameters, None, study.path)
    table = design_table(coded_df, factors, None)
    table[COLUMN] = labels
    spec = AugmentedDesign(study.design.type, dict(study.design.options), tuple(done)) if done else study.design
    aug_study = dataclasses.replace(study, design=spec)
    if model is not None and model != study.analysis.model:
        aug_study = dataclasses.replace(aug_study, analysis=dataclasses.replace(study.analysis, model=model))
    return Plan(aug_study, plan.backend, plan.prepared, plan.fingerprint, coded_df, natural, table), done


def _label(rec: dict) -> str:
    if rec["add"] in ("center", "lhs"):
        return f"{rec['add']}:{rec['n']}"
    return rec["add"]


def _history(info: dict) -> list[dict]:
    design = (info.get("study") or {}).get("design") or {}
    return [dict(a) for a in design.get("augment") or []]


def augment_folder(folder, add: str, alpha=None, study=None, model: str | None = None,
                   workers: int | None = None, progress=None, report: bool = True):
    """Add runs to a finished study folder, simulate only them, refit and rebuild the report.

    Parameters
    ----------
    folder : str or Path
        A folder written by ``doe run`` (``study.json``, ``design.csv``, the store).
    add : str
        ``"axial"``, ``"foldover"``, ``"center"``, ``"center:N"`` (or ``"centre"``,
        ``"centre:N"``) or ``"lhs:N"``.
    alpha : str or float, optional
        ``--add axial`` only: ``"rotatable"`` (default), ``"faced"`` or a number.
    study : str or Path, optional
        The study file (default: the one ``study.json`` names); it must be the
        study the folder was run with.
    model : {"quadratic", "first-order", "interaction"}, optional
        The model order fitted to the augmented design (default: the folder's);
        e.g. ``"quadratic"`` once axial points complete a factorial.
    workers : int, optional
        Simulation threads (default: the study's).
    progress : callable, optional
        :func:`doe.campaign.run.run_campaign`'s progress callback.
    report : bool
        Draw the maps and rebuild the report (what ``doe run`` does after the campaign).

    Returns
    -------
    RunSummary

    Raises
    ------
    HobmError
        One line, before anything is written: not a finished folder, a study
        that differs from the folder's, a design the augmentation does not fit,
        new runs outside the physical domain.

    Warns
    -----
    AugmentWarning
        The augmented design cannot fit the model it is fitted with well
        (:func:`fit_warning`), e.g. a CCD without a centre point; the runs are
        still added.
    """
    from doe.campaign.plan import prepare_design
    from doe.campaign.run import run_campaign

    folder = Path(folder)
    aug = parse_add(add, alpha)
    info_path = folder / "study.json"
    info = _folder_record(folder, info_path)
    path = Path(study) if study is not None else Path(str((info.get("study") or {}).get("path", "")))
    if not path.is_file():
        raise AugmentError(f"{info_path}: the study file {str(path)!r} it names is not found; "
                           "give it with --study")
    plan = prepare_design(path)
    _check_request(plan, path, model)
    from doe.folder.claim import claim_folder
    from doe.folder.store import ResultStore

    claim_folder(folder, create=False)  # a folder hobm-doe wrote, without links, before the store is opened
    history, was, study_hash = _augmentations(folder, info, aug)
    old, _ = augmented_plan(plan, history, was)
    if old.study.hash(plan.fingerprint) != study_hash:
        raise AugmentError(f"{path}: not the study {folder} was run with (its hash differs from "
                           f"{info_path}'s study_hash); run it first, or give the right one with --study")
    new, _ = augmented_plan(plan, history + [aug], model if model is not None else was)
    problem = fit_warning(new.coded.to_numpy(dtype=float), new.study.analysis.model, new.study.factor_names)
    if problem:
        import warnings

        warnings.warn(f"{folder / 'design.csv'}: {problem}", AugmentWarning, stacklevel=2)
    kw = {} if workers is None else {"workers": workers}
    if report:
        from doe.pipeline import draw_workspace_maps, finish_with_report

        kw.update(then=functools.partial(finish_with_report, progress=progress), draw_maps=draw_workspace_maps)
    # the intent is committed before anything is simulated or written, and dropped once all is
    # done: a kill in between leaves it, and the same command completes this augmentation
    with ResultStore(folder) as store:
        store.set_note(INTENT, {"add": aug, "history": history, "was": was, "from": study_hash})
    summary = run_campaign(new, out=folder, progress=progress, **kw)
    with ResultStore(folder) as store:
        store.set_note(INTENT, None)
    return summary


#: the store's note of an augmentation under way (:meth:`doe.folder.store.ResultStore.note`)
INTENT = "augment"


def _folder_record(folder: Path, info_path: Path) -> dict:
    """The folder's ``study.json``, once the folder is seen to be one ``doe run`` wrote (it has a store)."""
    try:
        info = json.loads(info_path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise AugmentError(f"{info_path}: not found; augment a folder written by `doe run`") from None
    except (OSError, ValueError) as exc:
        raise AugmentError(f"{info_path}: cannot be read ({exc})") from None
    if not (folder / "runs.sqlite").is_file():
        raise AugmentError(f"{folder / 'runs.sqlite'}: not found; augment a folder written by `doe run`")
    return info


def _check_request(plan, path: Path, model: str | None) -> None:
    """Refuse what augmentation cannot do: a blocked design, an unknown model order."""
    if "block" in plan.table.columns:
        raise AugmentError(f"{path}: [design] blocks: augmenting a blocked design is not supported "
                           "(the new runs would need a block of their own)")
    from doe.study import MODEL_ORDERS

    if model is not None and model not in MODEL_ORDERS:
        raise AugmentError(f"--model: found {model!r}; allowed: {', '.join(MODEL_ORDERS)}")


def _augmentations(folder: Path, info: dict, aug) -> tuple[list, str | None, str | None]:
    """``(history, was, study_hash)``: the augmentations made, the model order and study hash before them.

    After an augmentation stopped half-way (``study.json`` may already hold it),
    those of its intent: the same command completes that one, another is refused.
    """
    from doe.folder.store import ResultStore

    intent = ResultStore.peek_note(folder, INTENT)
    if isinstance(intent, dict) and isinstance(intent.get("history"), list):
        if intent.get("add") != aug:
            raise AugmentError(f"{folder}: an interrupted `doe augment --add {_label(intent['add'])}` is not "
                               "finished; run that command again to complete it first")
        return intent["history"], intent.get("was"), intent.get("from")
    was = ((info.get("study") or {}).get("analysis") or {}).get("model")
    return _history(info), was, info.get("study_hash")


__all__ = ["AugmentError", "AugmentWarning", "AugmentedDesign", "augment_folder", "augmented_plan", "fit_warning",
           "new_runs", "parse_add", "RULES", "SPELLINGS", "COLUMN", "LHS_SEED_OFFSET"]
