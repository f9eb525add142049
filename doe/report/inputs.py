"""Read a results folder written by ``doe run`` into one object.

The report never simulates: everything it shows comes from the files read
here. Which sections the report has follows from which files exist; a file
that a present section needs but that is missing or unreadable raises
:class:`ReportError` naming it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from doe.errors import HobmError, loaded_user_errors



#: the table of each traced run's named instants, beside the traces (``traces/``)
EVENTS_FILE = "events.csv"


class ReportError(HobmError):
    """A results folder cannot be rendered: a file it needs is missing or unreadable."""


def _read_csv(path: Path, required: tuple[str, ...] = ()) -> pd.DataFrame:
    try:
        df = pd.read_csv(path)
    except FileNotFoundError:
        raise ReportError(f"{path}: file not found") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ReportError(f"{path}: cannot be read as CSV ({exc})") from None
    missing = [c for c in required if c not in df.columns]
    if missing:
        raise ReportError(f"{path}: missing column(s) {', '.join(missing)}")
    return df


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise ReportError(f"{path}: file not found") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ReportError(f"{path}: invalid JSON ({exc})") from None
    except RecursionError:
        raise ReportError(f"{path}: invalid JSON (nested too deeply)") from None


def _text_reason(df: pd.DataFrame) -> None:
    """An empty ``reason`` column reads as NaN floats; make it text."""
    reason = df["reason"] if "reason" in df.columns else pd.Series("", index=df.index)
    df["reason"] = [r if isinstance(r, str) else "" for r in reason.astype(object)]


def _need(folder: Path, name: str, because: str) -> Path:
    path = folder / name
    if not path.is_file():
        raise ReportError(f"{folder}: {name} not found (needed for {because})")
    return path


@dataclass
class StudyFolder:
    """Everything the report shows, as read from one results folder.

    Attributes that are ``None`` (or empty) mean the file is absent and the
    sections built on it are left out.
    """

    path: Path
    study: dict = field(default_factory=dict)
    study_hash: str | None = None
    design: pd.DataFrame | None = None
    results: pd.DataFrame | None = None
    validation: pd.DataFrame | None = None
    limit_check: pd.DataFrame | None = None
    surrogates: dict[str, Any] = field(default_factory=dict)
    #: the refined surrogate (surrogate.json of a folder with [refine]); None: not refined
    refined: Any = None
    #: refine.csv (one row per refinement round) and limits.csv (the refined limit on its grid)
    refine_rounds: pd.DataFrame | None = None
    limits: pd.DataFrame | None = None
    timings: dict | None = None
    traces: dict[str, pd.DataFrame] = field(default_factory=dict)
    #: traces/events.csv: each run's instants the model names (e.g. stop_time) [s]
    events: pd.DataFrame | None = None
    torques: pd.DataFrame | None = None
    workspace_images: list[Path] = field(default_factory=list)
    #: workspace/workspace.json: margins, flagged segments, areas, placement
    workspace: dict | None = None
    #: study.json's ``model`` entry (what the model declares); None: not looked up yet
    declarations: dict | None = None
    #: study.json's ``versions``: the software the run used (None: an older folder)
    versions: dict | None = None

    # -- study settings (study.json: the runner's copy of the validated study) --
    @property
    def name(self) -> str:
        return str(self.study.get("name") or self.path.resolve().name)

    @property
    def description(self) -> str:
        return str(self.study.get("description", ""))

    @property
    def analysis(self) -> dict:
        return dict(self.study.get("analysis") or {})

    @property
    def model(self) -> dict:
        """What the study's model declares (study.json ``model``, else the model registry).

        ``analysis_defaults`` and ``report_sections`` of
        :meth:`sim_backend.model.Model.declarations`; empty when neither knows the model.
        """
        if self.declarations is None:
            self.declarations = _declarations(self.study.get("model"))
        return self.declarations

    @property
    def target(self) -> float:
        """The analysis target, in the response's unit (NaN when neither study nor model sets one)."""
        target = self.analysis.get("target", self.model.get("analysis_defaults", {}).get("target"))
        return math.nan if target is None else float(target)

    @property
    def solve_for(self) -> str | None:
        """The factor the limit is solved for (``[analysis] solve``), or None."""
        solve = self.analysis.get("solve")
        return None if solve is None else str(solve)

    @property
    def tune(self) -> str | None:
        """The factor tuned for the window and the optimum (``[analysis] tune``), or None.

        A folder written before ``tune`` existed gets the factor setting the
        model's declared tune parameter.
        """
        if "tune" in self.analysis:
            return self.analysis["tune"]
        parameter = self.model.get("analysis_defaults", {}).get("tune")
        for f in self.study.get("factors", []):
            if parameter and (f.get("parameter") or f.get("name")) == parameter and f.get("name") != self.solve_for:
                return f.get("name")
        return None

    def section(self, kind: str) -> dict | None:
        """The model's declared report section of ``kind`` (``responses``, ``roles``), or None."""
        return next((s for s in self.model.get("report_sections", []) if s.get("kind") == kind), None)

    @property
    def side(self) -> str:
        """``"upper"``: the limit is the largest feasible value of solve_for; ``"lower"``: the smallest."""
        side = str(self.analysis.get("side", "upper"))
        return side if side in ("upper", "lower") else "upper"

    @property
    def fixed(self) -> dict:
        """The study's fixed model and trajectory parameters."""
        return dict(self.study.get("fixed") or {})

    @property
    def factor_names(self) -> list[str]:
        """Factor names in the design's column order."""
        if self.design is not None:
            # a factor is a column with its coded twin (design.csv may also hold block, augment)
            cols = set(self.design.columns)
            return [c for c in self.design.columns if f"{c}_coded" in cols]
        return [f["name"] for f in self.study.get("factors", [])]

    @property
    def factor_units(self) -> dict[str, str]:
        units = {f.get("name"): f.get("units", "") for f in self.study.get("factors", [])}
        for rs in self.surrogates.values():
            units.update({k: v for k, v in getattr(rs, "units", {}).items() if v})
        return units

    @property
    def surrogate(self):
        """The surrogate of the primary response (the first one loaded), or None."""
        return next(iter(self.surrogates.values()), None)

    @property
    def done(self) -> pd.DataFrame:
        """Rows of results.csv whose run finished."""
        if self.results is None:
            return pd.DataFrame()
        return self.results[self.results["status"] == "done"]

    @property
    def failed(self) -> pd.DataFrame:
        if self.results is None:
            return pd.DataFrame()
        return self.results[self.results["status"] != "done"]

    # -- study types ----------------------------------------------------
    @property
    def has_surface(self) -> bool:
        return bool(self.surrogates)

    def applies(self, kind: str) -> bool:
        """Whether the model registers the report section ``kind``; by the files alone when the model is unknown."""
        return self.section(kind) is not None if self.model else True

    @property
    def has_traces(self) -> bool:
        """Traces to draw, and a model whose ``oscillation`` section shows them."""
        return bool(self.traces) and self.applies("oscillation")

    @property
    def has_coupled(self) -> bool:
        """torques.csv, and a model whose ``coupled_torques`` section shows it."""
        return self.torques is not None and self.applies("coupled_torques")


def _declarations(model: str | None) -> dict:
    """A model's declarations from the registry, for folders whose study.json lacks them."""
    if not model:
        return {}
    try:
        from sim_backend import registry

        backend = registry.get_backend(model)
        return backend.declarations()
    except Exception:  # noqa: BLE001 - an unknown or broken model: no model-specific sections
        return {}


def _load_surrogates(folder: Path) -> dict[str, Any]:
    paths = sorted(folder.glob("surrogate*.json"))
    if folder / "surrogate_quadratic.json" in paths:
        # a refined folder ([refine]): the report's diagnostics are the paper's quadratic;
        # surrogate.json holds the refined surrogate (refine.csv, limits.csv)
        paths.remove(folder / "surrogate.json") if folder / "surrogate.json" in paths else None
    if not paths:
        return {}
    try:
        import surrogate
    except ImportError as exc:  # pragma: no cover - surrogate ships with hobm-doe
        raise ReportError(f"{paths[0]}: the surrogate package cannot be imported ({exc})") from None
    out: dict[str, Any] = {}
    for p in paths:
        try:
            rs = surrogate.load(p)
        except loaded_user_errors() as exc:
            raise ReportError(f"{p}: {exc}") from None
        out[rs.response] = rs
    # the study's first response first: surrogate.json is the primary one
    primary = folder / "surrogate.json"
    if primary not in paths:
        primary = folder / "surrogate_quadratic.json"
    if primary in paths:
        first = surrogate.load(primary).response
        out = {first: out[first], **{k: v for k, v in out.items() if k != first}}
    return out


def load_folder(folder) -> StudyFolder:
    """Read a results folder.

    Parameters
    ----------
    folder : str or Path
        A folder written by ``doe run`` (or ``doe design`` + ``doe run``).

    Raises
    ------
    ReportError
        If the folder does not exist, holds nothing the report can show, or a
        file a present section needs is missing or unreadable.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise ReportError(f"{folder}: results folder not found")
    sf = StudyFolder(path=folder)

    if (folder / "study.json").is_file():
        info = _read_json(folder / "study.json")
        check_study_json(info, folder / "study.json")
        sf.study = dict(info.get("study") or {})
        if isinstance(info.get("model"), dict):
            sf.declarations = info["model"]
        sf.study_hash = info.get("study_hash")
        sf.versions = info.get("versions")

    sf.surrogates = _load_surrogates(folder)
    trace_dir = folder / "traces"
    trace_files = sorted(p for p in trace_dir.glob("*.csv") if p.name != EVENTS_FILE) if trace_dir.is_dir() else []
    if (trace_dir / EVENTS_FILE).is_file():
        sf.events = _read_csv(trace_dir / EVENTS_FILE, ("run_id",))
        sf.events["run_id"] = sf.events["run_id"].astype(str)
    if (folder / "torques.csv").is_file():
        sf.torques = _read_csv(folder / "torques.csv", ("t",))

    has_results = (folder / "results.csv").is_file()
    if sf.surrogates or trace_files or has_results:
        because = "the surrogate's diagnostics" if sf.surrogates else (
            "the oscillation traces" if trace_files else "the campaign")
        sf.results = _rows(_read_csv(_need(folder, "results.csv", because), ("run_id", "status")),
                           folder / "results.csv", "one per run of the design")
        sf.results["run_id"] = sf.results["run_id"].astype(str)
        _text_reason(sf.results)
        sf.design = _rows(_read_csv(_need(folder, "design.csv", "the campaign"), ("run_id",)),
                          folder / "design.csv", "one per run")
        sf.design["run_id"] = sf.design["run_id"].astype(str)
    if sf.surrogates:
        rs = sf.surrogate
        missing = [f for f in rs.factors if f not in sf.results.columns]
        if missing:
            raise ReportError(f"{folder / 'results.csv'}: missing factor column(s) {', '.join(missing)}")
        if rs.response not in sf.results.columns:
            raise ReportError(f"{folder / 'results.csv'}: missing response column {rs.response}")

    if (folder / "validation.csv").is_file():
        needs = ("status",) + ((*sf.surrogate.factors, sf.surrogate.response) if sf.surrogates else ())
        sf.validation = _read_csv(folder / "validation.csv", needs)
        _text_reason(sf.validation)
    ranges = {f.get("name"): (f.get("low"), f.get("high")) for f in sf.study.get("factors", [])}
    responses = list(dict.fromkeys([*sf.study.get("responses", []), *sf.surrogates]))
    for name, df in (("design.csv", sf.design), ("results.csv", sf.results), ("validation.csv", sf.validation)):
        if df is not None:
            _numeric_factors(df, sf.factor_names, folder / name, ranges)
            _numeric_columns(df, responses, folder / name, "response column")
    if (folder / "limit_check.csv").is_file():
        sf.limit_check = _read_csv(folder / "limit_check.csv", ("true_limit", "error"))
        _numeric_columns(sf.limit_check, ("true_limit", "surrogate_limit", "error"), folder / "limit_check.csv")
    if (folder / "surrogate_quadratic.json").is_file() and (folder / "surrogate.json").is_file():
        import surrogate

        try:
            sf.refined = surrogate.load(folder / "surrogate.json")
        except loaded_user_errors() as exc:
            raise ReportError(f"{folder / 'surrogate.json'}: {exc}") from None
        if (folder / "refine.csv").is_file():
            sf.refine_rounds = _rows(_read_csv(folder / "refine.csv", ("round", "simulations", "stop")),
                                     folder / "refine.csv", "one per refinement round")
            _numeric_columns(sf.refine_rounds, ("round", "simulations"), folder / "refine.csv")
            _finite_columns(sf.refine_rounds, ("round", "simulations"), folder / "refine.csv")
        if (folder / "limits.csv").is_file():
            grid = tuple(f for f in sf.refined.factors if f != sf.solve_for)
            limits = ("nominal_limit", "conservative_limit", "simulator_limit", "rel_error")
            sf.limits = _read_csv(folder / "limits.csv", grid + limits)
            _numeric_columns(sf.limits, grid + limits, folder / "limits.csv")
    if (folder / "timings.json").is_file():
        sf.timings = _read_json(folder / "timings.json")
        check_timings_json(sf.timings, folder / "timings.json")

    for p in trace_files:
        df = _read_csv(p, ("t",))
        sf.traces[p.stem] = df
    ws = folder / "workspace"
    if ws.is_dir():
        sf.workspace_images = sorted(ws.glob("*.png"))
        if (ws / "workspace.json").is_file():
            sf.workspace = _read_json(ws / "workspace.json")
            check_workspace_json(sf.workspace, ws / "workspace.json")

    if not (sf.surrogates or sf.results is not None or sf.torques is not None):
        raise ReportError(f"{folder}: results.csv not found (nothing to report)")
    return sf


def stop_time(trace: pd.DataFrame, rel_tol: float = 1e-6) -> float:
    """Time at which the payload stops moving in a trace [s].

    Taken from the trace's ``stop_time`` column when it has one; otherwise the
    first sample after the last step in which the payload (``payload_x/y/z``)
    moved by more than ``rel_tol`` times its largest step, so within one sample
    interval of the true stop. Falls back to the last sample when the trace has
    no payload position.
    """
    if "stop_time" in trace.columns:
        return float(trace["stop_time"].iloc[0])
    cols = [c for c in ("payload_x", "payload_y", "payload_z") if c in trace.columns]
    t = trace["t"].to_numpy(float)
    if not cols or len(t) < 2:
        return float(t[-1]) if len(t) else 0.0
    step = np.linalg.norm(np.diff(trace[cols].to_numpy(float), axis=0), axis=1)
    peak = float(np.nanmax(step))
    if not peak > 0:
        return float(t[0])
    moving = np.flatnonzero(step > rel_tol * peak)
    return float(t[moving[-1] + 1])


# -- the shapes of the folder's JSON files, checked before anything reads them -----------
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
