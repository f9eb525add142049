"""An interactive prediction profiler inside the self-contained report (inline JavaScript, no network).

One slider per factor, over the design range (an extrapolation switch widens it to
every design point) with a box to type a value; the predicted response with its
interval, the solve factor's limit, its limit at the chosen confidence and its safe
limit update as a slider moves, and each factor's response trace at the current
setting is drawn beside the others on one response scale (JMP's profiler layout).

The page carries the headline model itself (:meth:`surrogate.base.Surrogate.evaluable`),
so every number is the surrogate's own: for the quadratic its coded coefficients and
term exponents, the covariance of the coefficients s²(X'X)⁻¹, s² and the t quantiles
of the residual degrees of freedom (the nominal limit is the closed form of
``rs.limit``, :func:`surrogate.inversion.limit_coded`); for a Gaussian process its
length-scaled training inputs, alpha, Cholesky factor and normalisation; for a
maximum its components and their quantiles at the Bonferroni level. Limits of kinds
without a closed form, and every limit at a confidence, are the first crossing of
``rs.limit``: the same 129-point scan of the coded range, then the bracketing cell
to 1e-13. A kind with no such description (a GP with more training runs than
``EVALUABLE_ROWS``) is shown from a grid of its predictions and intervals computed
here (multilinear interpolation, exact at the grid's nodes, which the sliders step
onto), and the page says so.

All data go into a ``<script type="application/json">`` element through
:func:`json.dumps` with ``<``, ``>`` and ``&`` escaped, so no user text
(factor or response names) can close the script.
"""

from __future__ import annotations

import html
import json

import numpy as np
from scipy import stats

from doe.report._style import pretty_unit
from doe.report.labels import display
from doe.report.profiler_script import SCRIPT

#: two-sided interval levels offered by the profiler
LEVELS = (0.90, 0.95, 0.99)
#: grid points per factor for kinds without a closed form (at most; see :func:`grid_points`)
GRID = 15
#: most grid nodes in all for kinds without a closed form (the page carries five numbers per node)
GRID_NODES = 20000
#: about this many slider steps across a factor's range
SLIDER_STEPS = 1000


def grid_points(k: int) -> int:
    """Grid points per factor for ``k`` factors: :data:`GRID`, fewer when GRID**k would pass :data:`GRID_NODES`."""
    n = GRID
    while n > 3 and n ** k > GRID_NODES:
        n -= 1
    return n


def slider_steps(kind: str, n: int) -> int:
    """Steps across a slider's range: :data:`SLIDER_STEPS`, or a multiple of the grid's ``n - 1`` cells."""
    if kind == "quadratic":
        return SLIDER_STEPS
    return (n - 1) * max(1, round(SLIDER_STEPS / (n - 1)))


def _safe_json(obj) -> str:
    """JSON that can sit inside a <script> element: <, > and & escaped as \\u003c, \\u003e, \\u0026."""
    return (json.dumps(obj, allow_nan=False).replace("<", "\\u003c").replace(">", "\\u003e")
            .replace("&", "\\u0026"))


def _clean(x):
    a = np.asarray(x, dtype=float)
    return [None if not np.isfinite(v) else float(v) for v in a.ravel()]


def profiler_data(rs, target: float, solve: str | None, side: str = "upper", design=None) -> dict:
    """Everything the profiler's script needs, JSON-ready.

    ``range`` is the design range (the coding); ``range_extrap`` widens it to every
    design point (a CCD's axial points), shown only when the page's extrapolation
    switch is on. ``kind`` is ``"quadratic"`` (the closed form), ``"exact"`` (the
    page evaluates the fitted model: :meth:`~surrogate.base.Surrogate.evaluable`)
    or ``"grid"`` (interpolated predictions, for a kind with no description).
    """
    factors = list(rs.factors)
    rng, wide = {}, {}
    for f in factors:
        lo, hi = rs.coding[f]
        a, b = lo, hi
        if design is not None and f in getattr(design, "columns", []):
            a, b = min(lo, float(design[f].min())), max(hi, float(design[f].max()))
        rng[f] = [float(lo), float(hi)]
        wide[f] = [float(a), float(b)]
    data = {
        "factors": factors,
        "units": {f: rs.units.get(f, "") for f in factors},
        "response": rs.response,
        "response_unit": rs.units.get(rs.response, ""),
        "response_unit_shown": pretty_unit(rs.units.get(rs.response, "") or ""),
        "coding": {f: [float(v) for v in rs.coding[f]] for f in factors},
        "range": rng,
        "range_extrap": wide,
        "target": float(target) if np.isfinite(target) else None,
        "solve": solve if solve in factors else None,
        "side": side,
        "levels": list(LEVELS),
        # a response that never went below zero on the training runs is drawn on a physical axis
        "nonnegative": bool(rs.response_range[0] >= 0.0),
        "safe_margin": _safe_margin(rs, target, solve, side),
    }
    df = int(rs.df_resid or 0) if rs.supports["closed_form"] else 0
    data["t"] = {f"{lv:g}": float(stats.t.ppf(0.5 + 0.5 * lv, df)) for lv in LEVELS} if df > 0 else {}
    model = rs.evaluable(LEVELS)
    closed = rs.supports["closed_form"]  # the quadratic: its coefficients and their covariance
    if closed:
        data.update({
            "kind": "quadratic",
            "exponents": np.asarray(rs.exponents, int).tolist(),
            "params": _clean(rs.params),
            "cov": [_clean(r) for r in np.asarray(rs.cov_params, float)],
            "s2": float(rs.scale) if np.isfinite(rs.scale) else 0.0,
            "df": df,
            "transform": rs.transform,
            "boxcox_lambda": rs.boxcox_lambda,
            "model": model,
        })
    elif model is not None:
        data.update({"kind": "exact", "model": model})
    else:
        # the grid spans the design range: the sliders step onto its nodes, and there is no
        # extrapolation switch (nothing beyond the grid is known)
        data.update(_grid(rs, rng, factors))
    return data


def _safe_margin(rs, target, solve, side) -> float | None:
    """The verified safe margin when the profiler asks the question it was calibrated on, else None."""
    if solve is None or not np.isfinite(target):
        return None
    return rs.safe_margin(solve, float(target), side)


def _grid(rs, rng, factors) -> dict:
    """Predictions and 95 % intervals on a GRID^k lattice (kinds without a closed form)."""
    axes = [np.linspace(*rng[f], grid_points(len(factors))) for f in factors]
    mesh = np.meshgrid(*axes, indexing="ij")
    kw = {f: m.ravel() for f, m in zip(factors, mesh)}
    pred = np.asarray(rs.predict(**kw), float)
    out = {"kind": "grid", "axes": [a.tolist() for a in axes], "pred": _clean(pred)}
    if rs.supports["interval"]:  # a kind without intervals: the profiler shows none
        for kind in ("confidence", "prediction"):
            lo, hi = rs.predict_interval(kind=kind, level=0.95, **kw)
            out[f"{kind}_lo"], out[f"{kind}_hi"] = _clean(lo), _clean(hi)
    out["levels"] = [0.95]
    return out


def profiler_html(rs, target: float, solve: str | None, side: str = "upper", design=None, note: str = "") -> str:
    """The profiler's HTML: sliders and typed values, readouts, one trace per factor, the data and the script.

    ``note``: HTML put first, e.g. which surrogate this is and where the report's other numbers come from.
    """
    data = profiler_data(rs, target, solve, side, design)
    F = data["factors"]

    def name(n):  # a factor or response as the figures name it (the model's label)
        return html.escape(display(n))

    def unit(u):
        return f" {html.escape(pretty_unit(u))}" if u and u not in ("-", "1") else ""

    ru = unit(data["response_unit"])
    cells = []
    for i, f in enumerate(F):
        lo, hi = data["range"][f]
        c = 0.5 * (data["coding"][f][0] + data["coding"][f][1])
        n = len(data["axes"][i]) if data["kind"] == "grid" else 0
        step = (hi - lo) / slider_steps("grid" if n else "quadratic", n)
        cells.append(
            f'<div class="prof-cell"><svg id="profiler-trace-{i}" width="240" height="150" role="img" '
            f'aria-label="{name(rs.response)} against {name(f)}"></svg>'
            f'<label>{name(f)} = <b id="profiler-value-{i}"></b>{unit(data["units"][f])}<br>'
            f'<input type="range" id="profiler-slider-{i}" data-factor="{html.escape(f)}" min="{lo!r}" '
            f'max="{hi!r}" step="{step!r}" value="{c!r}"></label><br>'
            f'<input type="number" class="prof-typed" id="profiler-typed-{i}" step="any" '
            f'aria-label="{name(f)} typed"></div>')
    lv = "".join(f'<option value="{v:g}"{" selected" if v == 0.95 else ""}>{v * 100:g} %</option>'
                 for v in data["levels"])
    limit = ""
    if data["solve"] and data["target"] is not None:
        word = "largest" if side == "upper" else "smallest"
        su = unit(data["units"][data["solve"]])
        how_lim = "rs.limit" if data["kind"] != "grid" else "rs.limit of the interpolated prediction"
        cons = ("" if data["kind"] == "grid" else
                f'; at the chosen confidence (rs.limit(confidence=…), the one-sided prediction bound): '
                f'<b id="profiler-limit-conservative"></b>{su}')
        safe = ("" if data["safe_margin"] is None else
                f'; safe (calibrated on the simulator\'s checks, docs/surrogate.md): <b id="profiler-limit-safe"></b>{su}')
        limit = (f'<p>{html.escape(word.capitalize())} {name(data["solve"])} with the predicted '
                 f'{name(rs.response)} at or below {data["target"]:g}{ru} at the other sliders '
                 f'({how_lim}): <b id="profiler-limit"></b>{su} '
                 f'(status <span id="profiler-limit-status"></span>; its own slider does not change it){cons}{safe}.</p>')
    kind = rs.kind
    if data["kind"] == "quadratic":
        how = ("Exact: the page computes the fitted quadratic from its coefficients in coded units, and the "
               "interval from the coefficients' covariance s²(X'X)⁻¹, s² and the t quantile of the residual "
               "degrees of freedom, as rs.predict and rs.predict_interval do.")
    elif data["kind"] == "exact":
        how = (f"Exact: the page evaluates the fitted {kind} surrogate itself (each Gaussian process from its "
               "training runs, kernel and Cholesky factor; a maximum as the largest of its components, its "
               "interval at the Bonferroni level), as rs.predict, rs.predict_interval and rs.limit do. A "
               "Gaussian process of a deterministic simulator has no noise but its nugget, so its prediction "
               "and confidence intervals coincide.")
    else:
        how = (f"Approximate: the {kind} surrogate has no closed form, so the page interpolates (multilinear) a "
               f"grid of {len(data['axes'][0])} points per factor of its predictions and 95 % intervals computed "
               "when the report was written; the numbers are exact on the grid's nodes (the sliders step onto "
               "them) and between nodes off by at most h²/8 times the curvature along each factor, h the "
               "node spacing.")
    wider = any(data["range_extrap"][f] != data["range"][f] for f in F)
    switch = ('<label><input type="checkbox" id="profiler-extrapolate"> extrapolate: widen the sliders to every '
              'design point (beyond the design range the model is not checked)</label>'
              if wider and data["kind"] != "grid" else "")
    return (
        '<div id="profiler" class="profiler">' + (f'<p id="profiler-surrogate">{note}</p>' if note else "") +
        f'<p>Predicted {name(rs.response)}: <b id="profiler-prediction"></b>{ru}, '
        f'<select id="profiler-level" aria-label="interval level">{lv}</select> '
        '<select id="profiler-kind" aria-label="interval kind"><option value="confidence">confidence interval of '
        'the mean</option><option value="prediction">prediction interval of a new run</option></select> '
        f'<span id="profiler-lower"></span> to <span id="profiler-upper"></span>{ru}.</p>{limit}'
        f'<p>{switch}</p><div class="prof-grid">{"".join(cells)}</div>'
        f'<p class="meta">Each panel: the predicted {name(rs.response)} (line) and its interval (band) '
        'against one factor with the others at their sliders (type a value in the box under a slider to '
        'set it exactly); the red line marks the current setting, the '
        f'dashed line the target; all panels share one response scale. {html.escape(how)}</p>'
        f'<script type="application/json" id="profiler-data">{_safe_json(data)}</script>'
        f'<script id="profiler-code">{SCRIPT}</script></div>'
    )
