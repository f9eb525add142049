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

from doe.errors import loaded_user_errors
from doe.report.folder_checks import (ReportError, _finite_columns, _numeric_columns, _numeric_factors, _rows,
                                      check_study_json, check_timings_json, check_workspace_json)


#: the table of each traced run's named instants, beside the traces (``traces/``)
EVENTS_FILE = "events.csv"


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
    #: verify_jumps.csv (the refined limit on both sides of its jumps); None: no such file
    jumps: pd.DataFrame | None = None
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
        _read_study(sf, folder / "study.json")
    sf.surrogates = _load_surrogates(folder)
    trace_dir = folder / "traces"
    trace_files = sorted(p for p in trace_dir.glob("*.csv") if p.name != EVENTS_FILE) if trace_dir.is_dir() else []
    if (trace_dir / EVENTS_FILE).is_file():
        sf.events = _read_csv(trace_dir / EVENTS_FILE, ("run_id",))
        sf.events["run_id"] = sf.events["run_id"].astype(str)
    if (folder / "torques.csv").is_file():
        sf.torques = _read_csv(folder / "torques.csv", ("t",))
    _read_runs(sf, folder, bool(trace_files))
    _read_limits(sf, folder)
    if (folder / "timings.json").is_file():
        sf.timings = _read_json(folder / "timings.json")
        check_timings_json(sf.timings, folder / "timings.json")
    for p in trace_files:
        df = _read_csv(p, ("t",))
        sf.traces[p.stem] = df
    _read_workspace(sf, folder / "workspace")
    if not (sf.surrogates or sf.results is not None or sf.torques is not None):
        raise ReportError(f"{folder}: results.csv not found (nothing to report)")
    return sf


def _read_study(sf: StudyFolder, path: Path) -> None:
    """``study.json``: the study, the model's declarations, the hash and the versions."""
    info = _read_json(path)
    check_study_json(info, path)
    sf.study = dict(info.get("study") or {})
    if isinstance(info.get("model"), dict):
        sf.declarations = info["model"]
    sf.study_hash = info.get("study_hash")
    sf.versions = info.get("versions")


def _read_runs(sf: StudyFolder, folder: Path, traced: bool) -> None:
    """The design, its results and the validation runs, checked against the surrogate and the study."""
    has_results = (folder / "results.csv").is_file()
    if sf.surrogates or traced or has_results:
        because = "the surrogate's diagnostics" if sf.surrogates else (
            "the oscillation traces" if traced else "the campaign")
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


def _read_limits(sf: StudyFolder, folder: Path) -> None:
    """The limit check, and for a refined folder the refined surrogate, its rounds and its limits."""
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
        if (folder / "verify_jumps.csv").is_file():
            grid = tuple(f for f in sf.refined.factors if f != sf.solve_for)
            cols = ("jump", "side", "nominal_limit", "simulator_limit", "rel_error")
            sf.jumps = _read_csv(folder / "verify_jumps.csv", grid + cols)
            _numeric_columns(sf.jumps, grid + cols, folder / "verify_jumps.csv")


def _read_workspace(sf: StudyFolder, ws: Path) -> None:
    """The workspace maps and ``workspace.json``, when the run drew them."""
    if ws.is_dir():
        sf.workspace_images = sorted(ws.glob("*.png"))
        if (ws / "workspace.json").is_file():
            sf.workspace = _read_json(ws / "workspace.json")
            check_workspace_json(sf.workspace, ws / "workspace.json")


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


