"""The report's error, and the shapes of a results folder's files, checked before anything reads them.

A folder is the tool's output, but its files may be edited by hand: a JSON
document of the wrong shape or a table with a non-numeric, non-finite or
wildly out-of-range cell is one :class:`ReportError` line naming the file and
what is wrong, never a traceback further on.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from doe.errors import HobmError

class ReportError(HobmError):
    """A results folder cannot be rendered: a file it needs is missing or unreadable."""


def _expect(value, types, where: str, path: Path):
    """``value`` if it is one of ``types`` (a bool is no number), else the one-line error naming ``where``."""
    kinds = types if isinstance(types, tuple) else (types,)
    if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
        words = {dict: "an object", list: "an array", str: "a string", float: "a number", int: "a number",
                 type(None): "null", bool: "true/false"}
        names = " or ".join(dict.fromkeys(words[k] for k in kinds))
        raise ReportError(f"{path}: {where} must be {names}, found {json.dumps(value)[:60]}")
    return value


_NUMBER = (int, float)


def check_study_json(info: Any, path: Path) -> None:
    """Refuse a ``study.json`` whose entries the report reads have the wrong shape (one line naming the entry).

    The runner writes it; a hand-edited or foreign one is checked entry by
    entry, so that the report never fails on it with a traceback.
    """
    _expect(info, dict, "the file", path)
    study = _expect(info.get("study", {}), (dict, type(None)), "study", path) or {}
    _expect(info.get("study_hash"), (str, type(None)), "study_hash", path)
    for k in ("name", "description", "model"):
        _expect(study.get(k), (str, type(None)), f"study.{k}", path)
    for i, f in enumerate(_expect(study.get("factors", []), list, "study.factors", path)):
        _expect(f, dict, f"study.factors[{i}]", path)
        _expect(f.get("name"), str, f"study.factors[{i}].name", path)
        for k in ("units", "parameter"):
            _expect(f.get(k), (str, type(None)), f"study.factors[{i}].{k}", path)
        for k in ("low", "high"):
            _expect(f.get(k), _NUMBER + (type(None),), f"study.factors[{i}].{k}", path)
    for i, r in enumerate(_expect(study.get("responses", []), list, "study.responses", path)):
        _expect(r, str, f"study.responses[{i}]", path)
    _expect(study.get("fixed", {}), (dict, type(None)), "study.fixed", path)
    an = _expect(study.get("analysis", {}), (dict, type(None)), "study.analysis", path) or {}
    _expect(an.get("target"), _NUMBER + (type(None),), "study.analysis.target", path)
    for k in ("solve", "tune", "side", "response"):
        _expect(an.get(k), (str, type(None)), f"study.analysis.{k}", path)
    rep = _expect(study.get("report", {}), (dict, type(None)), "study.report", path) or {}
    _expect(rep.get("svg"), (bool, type(None)), "study.report.svg", path)
    versions = _expect(info.get("versions"), (dict, type(None)), "versions", path) or {}
    for k, v in versions.items():
        _expect(v, (str, type(None)), f"versions.{k}", path)
    model = info.get("model")
    if model is not None:
        _expect(model, dict, "model", path)
        defaults = _expect(model.get("analysis_defaults", {}), dict, "model.analysis_defaults", path)
        _expect(defaults.get("target"), _NUMBER + (type(None),), "model.analysis_defaults.target", path)
        _expect(defaults.get("tune"), (str, type(None)), "model.analysis_defaults.tune", path)
        for i, s in enumerate(_expect(model.get("report_sections", []), list, "model.report_sections", path)):
            where = f"model.report_sections[{i}]"
            _expect(s, dict, where, path)
            _expect(s.get("kind"), str, f"{where}.kind", path)
            for j, r in enumerate(_expect(s.get("responses", []), list, f"{where}.responses", path)):
                _expect(r, str, f"{where}.responses[{j}]", path)
            for k, v in _expect(s.get("roles", {}), dict, f"{where}.roles", path).items():
                _expect(v, str, f"{where}.roles.{k}", path)


def _numbers(v, where: str, path: Path, n: int | None = None) -> list:
    _expect(v, list, where, path)
    if n is not None and len(v) != n:
        raise ReportError(f"{path}: {where} must list {n} numbers, found {json.dumps(v)[:60]}")
    for i, x in enumerate(v):
        _expect(x, _NUMBER, f"{where}[{i}]", path)
    return v


def check_workspace_json(w: Any, path: Path) -> None:
    """Refuse a ``workspace/workspace.json`` whose entries the report's workspace section reads are misshapen."""
    _expect(w, dict, "the file", path)

    def need(d: dict, k: str, where: str):
        if k not in d:
            raise ReportError(f"{path}: {where}{k} is missing")
        return d[k]

    for k in ("hobm_min_margin", "hobm_threshold", "lwr_min_margin", "lwr_threshold"):
        _expect(need(w, k, ""), _NUMBER + (type(None),), k, path)
    for m in ("hobm", "lwr"):
        t = _expect(need(w, f"{m}_min_time", ""), _NUMBER + (type(None),), f"{m}_min_time", path)
        xyz = need(w, f"{m}_min_xyz", "")
        if t is not None or xyz is not None:
            _numbers(xyz, f"{m}_min_xyz", path, 3)
    for i, g in enumerate(_expect(need(w, "segments", ""), list, "segments", path)):
        _expect(g, dict, f"segments[{i}]", path)
        for k in ("machine", "kind"):
            _expect(need(g, k, f"segments[{i}]."), str, f"segments[{i}].{k}", path)
        for k in ("t_start", "t_end"):
            _expect(need(g, k, f"segments[{i}]."), _NUMBER, f"segments[{i}].{k}", path)
    _expect(need(w, "z", ""), _NUMBER, "z", path)
    _expect(need(w, "cooperative_area", ""), _NUMBER + (type(None),), "cooperative_area", path)
    pl = _expect(need(w, "placement", ""), dict, "placement", path)
    _expect(need(pl, "objective", "placement."), str, "placement.objective", path)
    for k in ("best_value", "gain"):  # null: not computed (NaN)
        _expect(need(pl, k, "placement."), _NUMBER + (type(None),), f"placement.{k}", path)
    for k in ("best_base", "naive_base"):
        _numbers(need(pl, k, "placement."), f"placement.{k}", path)


def check_timings_json(t: Any, path: Path) -> None:
    """Refuse a ``timings.json`` whose phases, notes or counts have the wrong shape."""
    _expect(t, dict, "the file", path)
    for k, v in _expect(t.get("phases", {}), dict, "phases", path).items():
        _expect(v, _NUMBER, f"phases.{k}", path)
    for i, n in enumerate(_expect(t.get("notes", []), list, "notes", path)):
        _expect(n, (str, type(None)), f"notes[{i}]", path)
    _expect(t.get("study_hash"), (str, type(None)), "study_hash", path)


#: largest |coded value| of a run the report accepts: no design of this tool goes beyond
#: about 3 (a rotatable CCD of 6 factors has alpha = 2.83); a value past 10 is a typing error
MAX_CODED = 10.0


def _numeric_factors(df: pd.DataFrame, factors, path: Path, ranges: dict | None = None) -> None:
    """Factor columns (and their ``_coded`` copies) hold finite numbers near the study's ranges.

    Every run has its point, a failed one too, so no cell is empty; ``ranges``
    (factor -> (low, high), from ``study.json``) bounds how far outside them a
    run may lie (:data:`MAX_CODED`).
    """
    factors = list(factors)
    _numeric_columns(df, factors, path, "factor column")
    _numeric_columns(df, [f"{f}_coded" for f in factors], path, "coded column")
    _finite_columns(df, factors + [f"{f}_coded" for f in factors], path)
    for f in factors:
        if f not in df.columns:
            continue
        x = pd.to_numeric(df[f], errors="coerce").to_numpy(float)
        lo, hi = (ranges or {}).get(f, (None, None))
        if isinstance(lo, (int, float)) and isinstance(hi, (int, float)) and hi > lo and len(x):
            coded = np.abs(x - 0.5 * (lo + hi)) / (0.5 * (hi - lo))
            j = int(np.argmax(coded))
            if coded[j] > MAX_CODED:
                raise ReportError(f"{path}: factor column {f!r} holds {x[j]!r} (row {j + 1}), far outside the "
                                  f"study's range {lo:g}-{hi:g} (more than {MAX_CODED:g} half-ranges from its centre)")


def _numeric_columns(df: pd.DataFrame, columns, path: Path, what: str = "table column") -> None:
    """Each of ``columns`` that ``df`` has holds numbers (empty cells, ``nan`` and ``inf`` allowed)."""
    for f in columns:
        if f in df.columns and not pd.api.types.is_numeric_dtype(df[f]):
            bad = pd.to_numeric(df[f], errors="coerce").isna() & df[f].notna()
            if not bad.any():  # no rows, or only empty cells
                continue
            row = int(np.flatnonzero(bad.to_numpy())[0])
            raise ReportError(f"{path}: {what} {f!r} must hold numbers, found {df[f].iloc[row]!r} "
                              f"(row {row + 1})")


def _finite_columns(df: pd.DataFrame, columns, path: Path) -> None:
    """Each of ``columns`` that ``df`` has holds a finite number in every row (numbers already checked)."""
    for f in columns:
        if f not in df.columns:
            continue
        x = pd.to_numeric(df[f], errors="coerce").to_numpy(float)
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            raise ReportError(f"{path}: column {f!r} must hold a finite number in every row, found "
                              f"{'an empty cell' if np.isnan(x[bad[0]]) else repr(x[bad[0]])} (row {int(bad[0]) + 1})")


def _rows(df: pd.DataFrame, path: Path, what: str) -> pd.DataFrame:
    """``df``, refused when it has no rows (the writer puts ``what`` in it)."""
    if not len(df):
        raise ReportError(f"{path}: no rows (it holds {what})")
    return df
