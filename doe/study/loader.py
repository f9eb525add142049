"""The one way into a study: :func:`load_study`, from a TOML file, a TOML string or a dict.

It rejects unknown keys, wrong types, missing required keys and values
outside what the model allows, raising :class:`~doe.errors.StudyError` whose
one-line message names the file, the key path, what was found and what is
allowed. It writes nothing anywhere. The ``[design]`` table is handed to the
design type its ``type`` names (:mod:`doe.designs`), which validates its own
options; the other tables are read by :mod:`doe.study.tables` and
:mod:`doe.study.refine_table`, the ``[analysis]`` table here.
"""

from __future__ import annotations

import dataclasses
import re
import tomllib
from pathlib import Path
from typing import Any

from doe.designs import design_runs, read_design
from doe.errors import StudyError, StudyWarning
from doe.study.refine_table import read_refine
from doe.study.schema import LIMIT_SIDES, MODEL_ORDERS, Analysis, Factor, ReportOptions, Study
from doe.study.tables import (check_sizes, get_model, read_constraints, read_desirability, read_execution,
                              read_factors, read_limit_checks)
from doe.toml_table import TomlTable as _Table
from doe.toml_table import kind as _kind
from sim_backend.registry import DEFAULT_MODEL

_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")


def _warn_duplicate_centres(path: Path, design) -> None:
    """Warn when centre points repeat one deterministic run (the simulators here are deterministic)."""
    center = design.options.get("center")
    if center is None:
        return
    center = (center,) if isinstance(center, int) else tuple(center)
    n = sum(center)
    per_block = center if design.options.get("blocks") else (n,)
    if max(per_block) > 1:
        import warnings

        warnings.warn(
            f"{path}: [design] center gives {n} centre runs; a deterministic simulation repeats "
            "itself exactly, so the store simulates the centre once and the fit counts identical "
            "runs once (collapse_replicates): they add no pure error", StudyWarning, stacklevel=3)


def load_study(path, backend=None) -> Study:
    """Read, validate and return a study: a TOML file, a TOML string or a dict.

    Parameters
    ----------
    path : str, Path or dict
        A TOML study file; or the TOML text itself (a string holding a
        newline or a ``[`` table header); or the parsed tables as a dict
        (``{"study": {...}, "factors": [...], ...}``). Messages about a string
        or a dict name ``<string>`` / ``<dict>`` as the file.
    backend : sim_backend.model.Model, optional
        The simulation model to validate against; by default the one named in
        ``[study] model`` is taken from :mod:`sim_backend.registry`.

    Returns
    -------
    Study

    Raises
    ------
    StudyError
        Missing or unreadable file, TOML syntax error, unknown key, wrong type,
        missing required key, or a value the model does not allow. The message
        names the file and the key path.
    """
    raw, path = _parse(path)
    top = _Table(path, "", raw, ("study", "factors", "design", "model", "trajectory",
                                 "responses", "analysis", "execution", "refine", "constraints",
                                 "desirability", "report"))
    head = _study_table(path, top)
    factors = read_factors(path, top)
    design = read_design(path, top.data.get("design"), len(factors))
    execution = read_execution(path, top.data.get("execution", {}))
    report = _report_table(path, top)
    # the design's size from its factors, before anything else is built from them (a grid of the
    # other factors for the limit checks has 5^(k-1) points)
    check_sizes(path, design, len(factors), 0, execution.max_runs)
    fixed, sections = _fixed_parameters(path, top)
    responses = _responses(path, top)
    # what only the model can tell: parameter names, domains, sections, responses,
    # and the [analysis] defaults it declares (sim_backend.model.AnalysisDefaults)
    if backend is None:
        backend = get_model(path, head["model"])
    an = _Table(path, "analysis", top.data.get("analysis", {}),
                ("target", "solve", "response", "validation_runs", "limit_checks", "fit", "traces", "side",
                 "tune", "model", "surrogate"))
    analysis = _analysis(an, head["model"], backend, factors, responses)

    check_sizes(path, design, len(factors), analysis.validation_runs, execution.max_runs)
    _warn_duplicate_centres(path, design)  # a design refused for its size gets its error, not a warning too

    from doe.model_check import check_against_model

    response = check_against_model(path, backend, factors, fixed, sections, responses, analysis.response)
    analysis = dataclasses.replace(analysis, response=response)
    listed = tuple(responses) or (response,)
    _check_maximum(an, analysis, backend, listed)
    planned = (design_runs(design, len(factors)) or 0) + analysis.validation_runs
    return Study(
        constraints=read_constraints(path, top.data.get("constraints", []), listed),
        desirability=read_desirability(path, top.data.get("desirability", []), listed),
        path=path, factors=tuple(factors), design=design, fixed=fixed, responses=listed,
        analysis=analysis, execution=execution,
        refine=read_refine(path, top, factors, analysis.solve, analysis.fit, backend=backend, response=response,
                           recorded=listed, planned=planned),
        report=report, **head,
    )


def _parse(path) -> tuple[dict, Path]:
    """The parsed tables of a study file, TOML text or dict, and the path messages name."""
    if isinstance(path, dict):
        return path, Path("<dict>")
    if isinstance(path, str) and ("\n" in path or path.lstrip().startswith("[")):
        text, path = path, Path("<string>")
    else:
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise StudyError(path, None, "no such study file") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise StudyError(path, None, f"cannot read study file ({exc})") from None
    try:
        return tomllib.loads(text), path
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(path, None, f"TOML syntax error: {exc}") from None


def _study_table(path: Path, top: _Table) -> dict[str, Any]:
    """``[study]``: name, description, seed, output, model (as :class:`Study` keywords)."""
    st = _Table(path, "study", top.required("study"),
                ("name", "description", "seed", "output", "model"))
    name = st.str("name", required=True)
    if not _NAME_RE.fullmatch(name):
        raise st.error("name", f"found {name!r}; a study name must be folder-safe: letters, "
                               "digits, '.', '_' or '-', starting with a letter or digit")
    description = st.str("description", "")
    seed = st.int("seed", 0, minimum=0)
    output_text = st.str("output", f"reports/{name}")
    if not output_text or any(ord(c) < 32 or ord(c) == 127 for c in output_text):
        raise st.error("output", f"found {output_text!r}; a folder path, without control characters")
    # a study file may come from someone else: it names a folder under the current one, never
    # one elsewhere (the command line's --out may point anywhere, that is the user's own choice)
    output_path = Path(output_text)
    if output_path.is_absolute() or output_text.startswith("\\") or ".." in output_path.parts:
        raise st.error("output", f"found {output_text!r}; a relative folder path without '..' "
                                 "(inside the current folder); give --out for a folder elsewhere")
    return {"name": name, "description": description, "seed": seed, "output": output_path,
            "model": st.str("model", DEFAULT_MODEL)}


def _report_table(path: Path, top: _Table) -> ReportOptions:
    """``[report]``: the formats written beside ``report.html`` (``svg``)."""
    rt = _Table(path, "report", top.data.get("report", {}), ("svg",))
    return ReportOptions(svg=rt.bool("svg", False))


def _fixed_parameters(path: Path, top: _Table) -> tuple[dict[str, Any], dict[str, str]]:
    """The merged ``[model]`` and ``[trajectory]`` tables, and the table each key came from."""
    fixed: dict[str, Any] = {}
    sections: dict[str, str] = {}
    for section in ("model", "trajectory"):
        tbl = top.data.get(section, {})
        if not isinstance(tbl, dict):
            raise StudyError(path, section, f"expected a table, found {_kind(tbl)} {tbl!r}")
        for k, v in tbl.items():
            if k in fixed:
                raise StudyError(path, f"{section}.{k}", f"{k!r} is also set in [{sections[k]}]; "
                                                         "set it once, in the table it belongs to")
            fixed[k] = v
            sections[k] = section
    return fixed, sections


def _responses(path: Path, top: _Table) -> list[str]:
    """``[[responses]]``: the names of the recorded responses, in order."""
    responses: list[str] = []
    raw_resp = top.data.get("responses", [])
    if not isinstance(raw_resp, list):
        raise StudyError(path, "responses", "expected an array of tables [[responses]], "
                                            f"found {_kind(raw_resp)} {raw_resp!r}")
    for i, r in enumerate(raw_resp):
        rt = _Table(path, f"responses[{i}]", r, ("name",))
        rname = rt.str("name", required=True)
        if rname in responses:
            raise rt.error("name", f"response {rname!r} is listed twice")
        responses.append(rname)
    return responses


def _analysis(an: _Table, model: str, backend, factors: list[Factor], responses: list[str]) -> Analysis:
    """``[analysis]``, its defaults the model's (``backend.analysis_defaults``, in parameter names)."""
    names = [f.name for f in factors]
    defaults = backend.analysis_defaults
    by_parameter = {f.parameter: f.name for f in factors}

    def default_factor(parameter):
        """The factor setting the model's default parameter, or None (not a factor here)."""
        return by_parameter.get(parameter) if parameter else None

    model_target = defaults.target
    if model_target is None and not an.has("target"):
        raise an.error("target", f"missing required key: model {model!r} declares no default target")
    target = an.number("target", model_target)
    solve = an.str("solve", None)
    default_solve = default_factor(defaults.solve)
    if solve is None:
        # the model's default applies when its parameter is a factor of the study
        solve = default_solve
    elif solve not in names:
        raise an.error("solve", f"found {solve!r}; must be one of the factors: "
                                f"{', '.join(repr(n) for n in names)}")
    if solve is None and an.has("limit_checks"):
        raise an.error("limit_checks", "limit checks need [analysis] solve (the factor to "
                                       f"solve for); model {model!r} names no default among the factors")
    model_order = an.choice("model", MODEL_ORDERS, "quadratic")
    surrogate_kind = an.str("surrogate", "quadratic")
    if surrogate_kind != "quadratic":  # "quadratic" is always a kind: only another needs the registry
        # (surrogate.kinds imports statsmodels: ~1 s that a rerun of a finished folder never needs)
        from surrogate.kinds import KINDS as _SURROGATE_KINDS

        surrogate_kind = an.choice("surrogate", tuple(_SURROGATE_KINDS), "quadratic")
    if surrogate_kind != "quadratic" and an.has("model") and model_order != "quadratic":
        raise an.error("model", f"model = {model_order!r} orders a polynomial; it needs "
                                f"surrogate = \"quadratic\", found surrogate = {surrogate_kind!r}")
    tune = an.str("tune", None)
    if tune is None:
        tune = default_factor(defaults.tune)
        tune = None if tune == solve else tune
    elif tune not in names or tune == solve:
        raise an.error("tune", f"found {tune!r}; must be one of the factors other than solve: "
                               f"{', '.join(repr(n) for n in names if n != solve)}")
    response = an.str("response", responses[0] if responses else defaults.response)
    if responses and response not in responses:
        # results.csv holds the listed responses only: the fit would find no column
        raise an.error("response", f"found {response!r}; must be one of the [[responses]]: "
                                   f"{', '.join(repr(r) for r in responses)}")
    validation_runs = an.int("validation_runs", 20, minimum=0)
    fit = an.bool("fit", True)
    traces = an.bool("traces", False)
    # the model's side goes with the model's solve factor; any other limit is "upper" unless set
    side = an.choice("side", LIMIT_SIDES,
                     defaults.side if solve is not None and solve == default_solve
                     else "upper")
    limit_checks = read_limit_checks(an, factors, solve)
    return Analysis(target=target, solve=solve, response=response, validation_runs=validation_runs,
                    limit_checks=limit_checks, fit=fit, traces=traces, side=side, tune=tune, model=model_order,
                    surrogate=surrogate_kind)


def _check_maximum(an: _Table, analysis: Analysis, backend, listed: tuple) -> None:
    """``surrogate = "maximum"`` needs the components the model declares, each recorded."""
    response = analysis.response
    if analysis.surrogate == "maximum":
        declared = tuple(backend.maxima.get(response, ()))
        if not declared or not all(c in listed for c in declared):
            why = (f"the model declares {response!r} the largest of {', '.join(declared)}: record "
                   f"each as a [[responses]] entry" if declared else
                   f"the model declares no components of {response!r}")
            raise an.error("surrogate", f"surrogate = \"maximum\" needs the components of the "
                                        f"response; {why}")
