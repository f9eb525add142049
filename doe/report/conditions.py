"""What was simulated, in plain words: the conditions block, the glossary, labelled statistics.

An engineer files the report with a robot cell; the numbers in it change with
the path, the speeds, the geometry and the design. The conditions block at the
top states all of them (read from ``study.json``, the model's parameter table
and ``surrogate.json``), the glossary says what every status word means, and
the helpers here print numbers to the digits they carry: a coefficient of
3.9e-14 next to one of 122 is round-off of the solver and is shown as 0.
"""

from __future__ import annotations

import html
import math
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd

from doe.report._style import pretty_unit
from doe.report.html import fmt, table

#: values smaller than this fraction of the largest in their table are solver round-off
NOISE = 1e-9

#: the two machines, spelled out once at the top of the report
ABBREVIATIONS = {
    "HOBM": "hand-operated balanced manipulator: the balancer that holds the payload",
    "LWR": "lightweight robot: the robot arm that moves the payload and feels its effort",
}

#: status words of rs.limit / rs.window / rs.optimum, in plain words
STATUSES = {
    "inside": "the answer lies inside the factor's design range (a crossing of the target, or the "
              "vertex of the optimum)",
    "all_feasible": "the whole design range meets the target; the limit is the end of the range, "
                    "the true limit lies further out",
    "high_feasible": "the high end of the range meets the target but some values below it do not "
                     "(the prediction rises, then falls); see the window",
    "low_feasible": "the low end of the range meets the target but some values above it do not; "
                    "see the window",
    "none_feasible": "no value in the design range meets the target",
    "low_infeasible": "the low end of the range already exceeds the target and only values further up meet "
                      "it: no limit from the low end; see the window",
    "high_infeasible": "the high end of the range already exceeds the target and only values further down "
                       "meet it: no limit from the high end; see the window",
    "boundary": "the prediction has no minimum inside the range; the better end of the range is given",
    "extrapolation": "a fixed factor lies outside its design range: answered anyway, trust it less",
}

#: fit statistics of surrogate.json: label and one-line meaning
FIT_STATS = {
    "n": ("runs fitted", "design runs the quadratic was fitted to"),
    "n_dropped": ("runs dropped", "runs left out (failed or non-finite response)"),
    "p": ("terms", "coefficients of the quadratic, the intercept included"),
    "df_resid": ("residual degrees of freedom", "runs minus terms: what is left to estimate the noise"),
    "r2": ("R²", "share of the response's variation the fit explains (1 = all)"),
    "adj_r2": ("adjusted R²", "R² penalised for the number of terms"),
    "pred_r2": ("predicted R²", "R² of leave-one-out predictions (from PRESS): how well a new run is predicted"),
    "press": ("PRESS", "sum of squared leave-one-out prediction errors [response unit²]"),
    "rmse": ("residual standard error s", "typical misfit of a design run [response unit]"),
    "mean": ("mean response", "mean of the fitted runs [response unit]"),
    "cv_percent": ("coefficient of variation [%]", "s as a percentage of the mean response"),
    "f_value": ("model F", "regression mean square over residual mean square"),
    "f_pvalue": ("model p-value", "chance of an F this large if no term mattered"),
    "scale": ("scale of the fit", "response: fitted as given; otherwise the transform"),
    "alpha": ("significance level α", "level of the tests and intervals of the tables"),
    "lack_of_fit_note": ("lack of fit", "whether a lack-of-fit test could be made"),
}

#: validation statistics: label and meaning
VALIDATION_STATS = {
    "n": ("validation runs", "held-out runs (seeded Latin hypercube inside the design range)"),
    "n_dropped": ("runs dropped", "validation runs that failed"),
    "rmse": ("RMSE", "root-mean-square prediction error on the held-out runs [response unit]"),
    "max_abs_error": ("largest error", "largest |prediction − simulation| [response unit]"),
    "mean_abs_error": ("mean error", "mean |prediction − simulation| [response unit]"),
    "r2": ("R² on held-out runs", "share of the held-out runs' variation the surrogate predicts"),
    "rmse_pct_of_range": ("RMSE [% of range]", "RMSE as a percentage of the observed response range"),
    "max_abs_error_pct_of_range": ("largest error [% of range]", "largest error as a percentage of that range"),
}


def denoise(values, scale: float | None = None) -> np.ndarray:
    """Values below :data:`NOISE` times ``scale`` (default the largest |value|) set to 0."""
    a = np.asarray(values, dtype=float).copy()
    s = float(np.nanmax(np.abs(a))) if scale is None and np.any(np.isfinite(a)) else (scale or 0.0)
    a[np.abs(a) < NOISE * s] = 0.0
    return a


#: columns whose round-off is relative to their largest value (not t, F or p-values)
MAGNITUDES = ("coef", "ci_low", "ci_high", "sum_sq", "mean_sq")


def denoise_frame(df: pd.DataFrame) -> pd.DataFrame:
    """The magnitude columns of ``df`` (:data:`MAGNITUDES`) with round-off below :data:`NOISE` of their largest shown as 0."""
    out = df.copy()
    for c in out.columns:
        if c in MAGNITUDES and pd.api.types.is_float_dtype(out[c]):
            out[c] = denoise(out[c].to_numpy(float))
    return out


def glossary(sf, folded: bool = False) -> str:
    """The abbreviations and every status word the page uses (those of a surrogate's answers), in plain words."""
    abbr = "".join(f"<dt>{k}</dt><dd>{html.escape(v)}</dd>" for k, v in ABBREVIATIONS.items())
    side = sf.side
    other_side = {"upper": ("low_feasible", "high_infeasible"), "lower": ("high_feasible", "low_infeasible")}
    # the status words are the answers of rs.limit / window / optimum: none without a surrogate
    words = ([w for w in STATUSES if w not in other_side.get(side, ())]
             if getattr(sf, "surrogate", None) is not None else [])
    st = "".join(f"<dt><code>{w}</code></dt><dd>{html.escape(STATUSES[w])}</dd>" for w in words)
    coded = ("<dt>coded units</dt><dd>each factor mapped so that its design range's low end is −1 and its "
             "high end +1; the coefficient tables use them</dd>")
    return (f'<details class="glossary" id="glossary"{"" if folded else " open"}><summary>Words used in this '
            f"report</summary><dl>{abbr}{coded}{st}</dl></details>")


def status_title(status: str) -> str:
    """``status`` with its plain meaning as a tooltip and a link to the glossary."""
    s = str(status)
    meaning = STATUSES.get(s)
    if meaning is None:
        return html.escape(s)
    return f'<abbr title="{html.escape(meaning)}">{html.escape(s)}</abbr>'


def _with_unit(meaning: str, unit: str) -> str:
    """``meaning`` with its placeholder "response unit" replaced by the response's unit, when it has one."""
    if not unit or unit in ("-", "1"):
        return meaning
    u = pretty_unit(unit)
    return meaning.replace("[response unit²]", f"[({u})²]").replace("[response unit]", f"[{u}]")


def fit_stats_table(stats_: dict, unit: str = "", table_id: str = "fit-stats") -> str:
    """The fit statistics with proper labels and a one-line meaning each (``unit``: the response's)."""
    rows = []
    keys = [k for k in FIT_STATS if k in stats_] + [k for k in stats_ if k not in FIT_STATS]
    for key in keys:
        if isinstance(stats_[key], (dict, list)) or stats_[key] is None:
            continue
        label, meaning = FIT_STATS.get(key, (key.replace("_", " "), ""))
        v = stats_[key]
        rows.append({"statistic": label, "value": v if not isinstance(v, str) else v,
                     "meaning": _with_unit(meaning, unit), "key": key})
    df = pd.DataFrame(rows, columns=["statistic", "value", "meaning", "key"])
    return _mixed_table(df, table_id, "Fit statistics (surrogate.json statistics; key = its name there)")


def validation_table(val: dict, unit: str = "", table_id: str = "validation") -> str:
    rows = []
    for key, v in val.items():
        if isinstance(v, (list, dict)):
            continue
        label, meaning = VALIDATION_STATS.get(key, (key.replace("_", " "), ""))
        rows.append({"quantity": label, "value": v, "meaning": _with_unit(meaning, unit), "key": key})
    df = pd.DataFrame(rows, columns=["quantity", "value", "meaning", "key"])
    return _mixed_table(df, table_id, "Out-of-sample error of the surrogate (surrogate.json validation)")


def _mixed_table(df: pd.DataFrame, table_id: str, caption: str) -> str:
    """A table whose value column mixes numbers and words: numbers right-aligned, 6 digits."""
    head = "".join(f'<th class="{"" if c == "value" else "text"}">{html.escape(c)}</th>' for c in df.columns)
    body = []
    for _, r in df.iterrows():
        cells = []
        for c in df.columns:
            v = r[c]
            num = isinstance(v, (int, float, np.number)) and not isinstance(v, bool)
            cells.append(f'<td class="{"" if num else "text"}">{fmt(v) if num else html.escape(str(v))}</td>')
        body.append(f"<tr>{''.join(cells)}</tr>")
    return (f'<table id="{table_id}"><caption>{html.escape(caption)}</caption><thead><tr>{head}</tr></thead>'
            f"<tbody>{''.join(body)}</tbody></table>")


def _power(u: str, e: int) -> str:
    u = pretty_unit(u)
    if e == 1:
        return u
    sup = pretty_unit(f"^{e}")
    return f"({u}){sup}" if any(c in u for c in "/·*") else f"{u}{sup}"


def term_units(rs) -> list[str]:
    """Unit of each natural-units coefficient of ``rs`` (response unit over the term's factor units), in term order.

    Empty strings where a factor has no unit; an empty list for a transformed
    response (its coefficients are in the transform's scale) or a kind without
    term exponents.
    """
    if not rs.supports["closed_form"] or rs.transform:  # a polynomial in the response's own scale
        return []
    exps = rs.exponents
    ru = rs.units.get(rs.response, "")
    ru = pretty_unit(ru) if ru and ru not in ("-", "1") else "1"
    out = []
    for row in exps:
        pieces = []
        for f, e in zip(rs.factors, row):
            u = rs.units.get(f, "")
            if e and u and u not in ("-", "1"):
                pieces.append(_power(u, int(e)))
        if not pieces:
            out.append("" if ru == "1" else ru)
            continue
        # a compound unit (N·m, m/s²) in parentheses wherever it could be misread
        bare = [q if q.startswith("(") or not any(c in q for c in "/·*") else f"({q})" for q in pieces]
        den = bare[0] if len(bare) == 1 else f"({'·'.join(bare)})"
        out.append(f"{ru}/{den}" if ru != "1" else f"1/{den}")
    return out


def canonical_html(can, factors: list[str], units: dict) -> str:
    """Stationary point, its kind and the eigen-decomposition as a matrix (rows factors, columns eigenvalues)."""
    if not isinstance(can, dict):
        return "<p>not available</p>"
    rows = []
    sc, sn = can.get("stationary_coded") or {}, can.get("stationary_natural") or {}
    for f in factors:
        if f in sc:
            u = units.get(f, "")
            rows.append({"factor": f, "stationary point (coded)": float(sc[f]),
                         "stationary point (natural)": float(sn.get(f, math.nan)),
                         "unit": pretty_unit(u) if u else ""})
    parts = []
    kind = str(can.get("kind", ""))
    inside = can.get("inside")
    pred = can.get("predicted")
    words = {"minimum": "a minimum", "maximum": "a maximum", "saddle": "a saddle point (neither minimum "
             "nor maximum)", "ridge": "a ridge (flat along one direction)"}
    sentence = (f"The quadratic's stationary point is {html.escape(words.get(kind, kind or 'not classified'))}"
                + ("" if inside is None else (", inside the design region" if inside else
                                              ", outside the design region (so the region's optimum lies on its edge)"))
                + ("" if pred is None else f"; predicted response there {fmt(float(pred))}") + ".")
    parts.append(f"<p>{sentence}</p>")
    if rows:
        parts.append(table(pd.DataFrame(rows), table_id="canonical",
                           caption="Stationary point of the quadratic (canonical analysis)"))
    ev, vec = can.get("eigenvalues"), can.get("eigenvectors")
    if ev is not None and vec is not None:
        V = denoise(np.asarray(vec, dtype=float), 1.0)
        lam = denoise(np.asarray(ev, dtype=float))
        cols = [f"λ{i + 1} = {fmt(float(v))}" for i, v in enumerate(lam)]
        df = pd.DataFrame(V, index=pd.Index(factors[:V.shape[0]], name="factor"), columns=cols)
        parts.append(table(df, table_id="eigenvectors", index=True,
                           caption="Eigenvalues (coded units) and eigenvectors (one column per eigenvalue): "
                                   "the response curves up along directions of positive λ, down along negative"))
    return "".join(parts)


# -- the conditions block ------------------------------------------------------
def _versions(sf) -> tuple[dict, str]:
    """Software versions of the run (study.json), else the fit's (surrogate.json), else of this rendering."""
    info = dict(sf.versions or {})
    if info:
        return info, "of the run (study.json)"
    out = {}
    created = dict(getattr(sf.surrogate, "created", {}) or {}) if sf.surrogate is not None else {}
    for name in ("hobm-doe", "mujoco", "statsmodels", "numpy"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    if created.get("statsmodels"):
        out["statsmodels"] = created["statsmodels"]
    return out, "of this rendering (the folder does not record the run's)"


def _value(v, unit: str = "") -> str:
    u = pretty_unit(unit) if unit and unit not in ("-", "1") else ""
    if isinstance(v, (list, tuple)):
        txt = "[" + ", ".join(fmt(float(x)) if isinstance(x, (int, float)) else html.escape(str(x)) for x in v) + "]"
    elif isinstance(v, bool):
        txt = "yes" if v else "no"
    elif isinstance(v, (int, float)):
        txt = fmt(float(v)) if isinstance(v, float) else str(v)
    elif v is None:
        txt = "(derived)"
    else:
        txt = html.escape(str(v))
    return f"{txt} {html.escape(u)}".strip()


def _parameters(model: str | None):
    try:
        from sim_backend import registry

        return dict(registry.get_backend(model).parameters)
    except Exception:  # noqa: BLE001 - an unknown model: the study's values alone
        return {}


def conditions_sentence(sf) -> str:
    """The model's one sentence of the study's conditions (escaped), or the fixed values listed."""
    try:
        from sim_backend import registry

        model = registry.get_backend(sf.study.get("model"))
    except Exception:  # noqa: BLE001 - an unknown model: nothing to say beyond the table
        return ""
    try:
        text = model.conditions(dict(sf.fixed))
    except Exception:  # noqa: BLE001 - a model's sentence must not break the report
        return ""
    return html.escape(text) + ' All conditions: <a href="#conditions-fold">Conditions of the study</a>, below.'


def _readmes(sf) -> list[tuple[str, str]]:
    """(shown path, README text) of the model's README(s); the page carries them (no outside link)."""
    out = []
    readmes = sf.model.get("readmes")
    if readmes is None:  # a folder written before models declared their READMEs
        from doe.report.inputs import _declarations

        readmes = _declarations(sf.study.get("model")).get("readmes", [])
    for rel in readmes or []:
        import sim_backend

        path = Path(sim_backend.__file__).parent / rel
        shown = f"sim_backend/{rel}"
        out.append((shown, path.read_text(encoding="utf-8") if path.is_file() else ""))
    return out


def render_markdown(text: str) -> str:
    """A model README as HTML: CommonMark and tables (markdown-it-py), raw HTML in it escaped.

    The README is the model's own file, but it is still text from outside the page:
    ``html=False`` renders any tag in it as text, and links keep only safe schemes.
    """
    from markdown_it import MarkdownIt

    md = MarkdownIt("commonmark", {"html": False}).enable("table")
    return md.render(text)


def readme_appendix(sf) -> str:
    """The model's READMEs, collapsed, at the end of the page: the conditions block links here."""
    parts = [f'<details id="model-readme-{i}"><summary>{html.escape(shown)}</summary>'
             f'<div class="readme">{render_markdown(text)}</div></details>'
             for i, (shown, text) in enumerate(_readmes(sf)) if text]
    return ('<section id="model-readmes"><h2>The model\'s parameters (its README)</h2>' + "".join(parts)
            + "</section>") if parts else ""


def design_text(sf) -> str:
    d = dict(sf.study.get("design") or {})
    kind = str(d.get("type", "?"))
    parts = [kind]
    if kind == "ccd":
        parts.append(f"face {d.get('face')}")
        alpha = d.get("alpha")
        des = sf.design
        coded = [c for c in des.columns if c.endswith("_coded")] if des is not None else []
        if coded:
            a = float(np.nanmax(np.abs(des[coded].to_numpy(float))))
            parts.append(f"alpha {alpha} = {a:.4g}" if alpha is not None else f"alpha {a:.4g}")
        elif alpha is not None:
            parts.append(f"alpha {alpha}")
    if d.get("center") is not None and kind in ("ccd", "box-behnken"):
        c = d["center"]
        parts.append(f"centre points {c[0]} factorial + {c[1]} axial" if isinstance(c, list) and len(c) == 2
                     else f"centre points {c}")
    if d.get("levels") is not None:
        parts.append(f"levels {d['levels']}")
    if d.get("criterion"):
        parts.append(f"criterion {d['criterion']}")
    for a in d.get("augment") or ():  # doe augment: what was added, with its run_id range
        runs = a.get("runs") or ["?", "?"]
        parts.append(f"augmented by {a.get('add')} (runs {runs[0]}-{runs[1]})")
    n = len(sf.design) if sf.design is not None else None
    if n is not None:
        parts.append(f"{n} runs")
    return ", ".join(html.escape(str(x)) for x in parts)


def _component_name(c) -> str:
    """A component's response name: a surrogate object's ``response``, a JSON document's ``response.name``."""
    if isinstance(c, dict):
        r = c.get("response")
        return str(r.get("name") if isinstance(r, dict) else r)
    return str(getattr(c, "response", c))


def surrogate_text(rs) -> str:
    """One surrogate in words: its kind (``rs.kind``), what it is, its response and its training runs.

    Generic over kinds: the quadratic's terms and transform, a composite's
    ``component_kind`` and ``components``, a kernel's name from its statistics;
    the training-run count is ``stats["n"]`` (``n_dropped`` when some were left out).
    """
    if rs is None:
        return "none fitted"
    kind = rs.kind
    stats_ = dict(rs.stats or {})
    bits = [kind]
    if rs.supports["closed_form"]:  # the quadratic kind: its terms
        what = "response surface (least squares in coded units, statsmodels)"
        if rs.transform:
            what += f", {rs.transform} transformed response"
        if rs.reduction:
            what += ", reduced model"
        bits.append(f"{what}, {len(rs.terms)} terms")
    elif kind == "maximum":
        comps = rs.components
        names = [_component_name(c) for c in comps]
        ck = rs.component_kind or stats_.get("component_kind") or "?"
        bits.append(f"the largest of {len(comps)} {ck} surrogates, one per component ({', '.join(names)})")
    elif stats_.get("kernel"):
        bits.append(f"kernel {stats_['kernel']}")
    n = stats_.get("n")
    runs = "" if n is None else f", trained on {int(n)} runs"
    dropped = int(stats_.get("n_dropped") or 0)
    if dropped:
        runs += f" ({dropped} dropped: failed or non-finite)"
    return html.escape(f"{bits[0]}: {'; '.join(bits[1:]) or 'surrogate'}, of {rs.response}{runs}")


def surrogate_rows(sf) -> list[tuple[str, str]]:
    """The surrogate(s) behind the report's numbers, each with its kind, runs and what it answers."""
    if sf.surrogate is None:
        return [("surrogate", "none fitted")]
    rows = []
    if sf.refined is not None:
        rows.append(("surrogate behind the headline limit",
                     surrogate_text(sf.refined) + " (the refined surrogate, surrogate.json: the summary's "
                     "limit, optimum and window, the refinement section and limits.csv)"))
        rows.append(("surrogate behind the other numbers",
                     surrogate_text(sf.surrogate) + " (the paper's, surrogate_quadratic.json: the profiler, "
                     "the surface maps, the window and optimum sections, the fit statistics and diagnostics)"))
    else:
        rows.append(("surrogate", surrogate_text(sf.surrogate)))
    others = [rs for name, rs in sf.surrogates.items() if name != sf.surrogate.response]
    if others:
        rows.append(("surrogates of the other responses", "; ".join(surrogate_text(rs) for rs in others)))
    return rows


def no_question(sf) -> str:
    """Why the study answers no limit ("no limit question: ..."), or "" when it asks one.

    Said in the conditions and, in place of the answer, on the report's first screen.
    """
    if sf.analysis.get("fit") is False:
        return ("no limit question: [analysis] fit = false, so the runs are shown as simulated "
                "and no limit, window or optimum is answered")
    if not (sf.solve_for and math.isfinite(sf.target)):
        return ("no limit question (the study sets no target with a factor to solve for): "
                "no limit, window or optimum is answered")
    return ""


def conditions_block(sf, units: dict) -> str:
    """The conditions of the study at the top of the report: everything that changes the answer."""
    rows: list[tuple[str, str]] = []
    model = sf.study.get("model") or "?"
    readmes = _readmes(sf)
    link = "; ".join(f'<a href="#model-readme-{i}">{html.escape(shown)}</a>' if text else html.escape(shown)
                     for i, (shown, text) in enumerate(readmes))
    rows.append(("model", f"<code>{html.escape(str(model))}</code>" + (f" (parameters, units and sources: {link})"
                                                                        if link else "")))
    params = _parameters(model)
    fixed = sf.fixed
    set_by_factor = {f.get("parameter") or f.get("name") for f in sf.study.get("factors", [])}
    for k, v in fixed.items():
        par = params.get(k)
        unit = getattr(par, "unit", "")
        doc = getattr(par, "doc", "")
        rows.append((html.escape(k), _value(v, unit) + (f' <span class="doc">{html.escape(doc)}</span>' if doc
                                                         else "")))
    defaults = [(k, p) for k, p in params.items() if k not in fixed and k not in set_by_factor]
    if defaults:
        txt = "; ".join(f"<span title=\"{html.escape(p.doc)}\">{html.escape(k)} = {_value(p.default, p.unit)}</span>"
                        for k, p in defaults)
        rows.append(("model defaults used", txt))
    facs = "; ".join(
        f"{html.escape(str(f.get('name')))} {fmt(float(f.get('low')))} to {fmt(float(f.get('high')))}"
        f"{(' ' + html.escape(pretty_unit(f.get('units')))) if f.get('units') not in (None, '', '-') else ''}"
        + (f" (sets {html.escape(str(f.get('parameter')))})" if f.get("parameter") not in (None, f.get("name")) else "")
        for f in sf.study.get("factors", []))
    rows.append(("factors (design range)", facs))
    rows.append(("design", design_text(sf)))
    rows.extend(surrogate_rows(sf))
    an = sf.analysis
    resp = an.get("response")
    tgt = sf.target
    bits = []
    if resp:
        bits.append(f"response {html.escape(str(resp))}")
    if math.isfinite(tgt):
        bits.append(f"target {fmt(tgt)}{' ' + html.escape(pretty_unit(units.get(resp, ''))) if resp and units.get(resp) else ''}")
    if sf.solve_for:
        bits.append(f"solve {html.escape(sf.solve_for)} ({'largest' if sf.side == 'upper' else 'smallest'} "
                    "feasible value)")
    if sf.tune:
        bits.append(f"tune {html.escape(str(sf.tune))}")
    none = no_question(sf)
    if none and an.get("fit") is False:
        bits = bits[:1] + [none]  # the model's target and factor: nothing is fitted to answer them
    elif none:
        bits.append(none)
    if bits:
        rows.append(("analysis", ", ".join(bits)))
    vers, whose = _versions(sf)
    rows.append((f"software {html.escape(whose)}", ", ".join(f"{html.escape(k)} {html.escape(str(v))}"
                                                           for k, v in vers.items())))
    if sf.study_hash:
        rows.append(("study hash", f"<code>{html.escape(sf.study_hash)}</code> (changes with any setting above "
                                   "and with the model's fingerprint)"))
    body = "".join(f'<tr><th class="text">{k}</th><td class="text">{v}</td></tr>' for k, v in rows)
    return (f'<div class="conditions" id="conditions"><h2>Conditions of the study</h2>'
            f'<table id="conditions-table"><tbody>{body}</tbody></table></div>')
