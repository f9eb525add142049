"""An interactive prediction profiler inside the self-contained report (inline JavaScript, no network).

One slider per factor; the predicted response with its interval and the solve
factor's limit update as a slider moves, and each factor's response trace at
the current setting is drawn beside the others on one response scale (JMP's
profiler layout).

For the quadratic the page carries the model itself, so every number is exact:
the coded coefficients and term exponents, the coding (low, high) of each
factor, the covariance of the coefficients s²(X'X)⁻¹, the residual variance s²
and the two-sided t quantiles of the offered levels for the residual degrees of
freedom; the limit is the closed form of ``rs.limit`` (the first crossing of
the target from the feasible end of the solve factor's range, as
``surrogate.inversion.limit_coded``). A surrogate kind without a closed form
is shown from a dense grid of its predictions and intervals computed here
(multilinear interpolation, exact at the grid's nodes), and the page says so;
its limit is the first crossing of the interpolated prediction, which is
piecewise linear along the solve factor. For such kinds the sliders step
through the grid's nodes (each grid cell is a whole number of slider steps),
so a slider can sit exactly on a node.

All data go into a ``<script type="application/json">`` element through
:func:`json.dumps` with ``<``, ``>`` and ``&`` escaped, so no user text
(factor or response names) can close the script.
"""

from __future__ import annotations

import html
import itertools
import json

import numpy as np
from scipy import stats

from doe.report._style import pretty_unit
from doe.report.labels import display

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
    """Everything the profiler's script needs, JSON-ready."""
    factors = list(rs.factors)
    rng = {}
    for f in factors:
        lo, hi = rs.coding[f]
        a, b = lo, hi
        if design is not None and f in getattr(design, "columns", []):
            a, b = min(lo, float(design[f].min())), max(hi, float(design[f].max()))
        rng[f] = [float(a), float(b)]
    data = {
        "factors": factors,
        "units": {f: rs.units.get(f, "") for f in factors},
        "response": rs.response,
        "response_unit": rs.units.get(rs.response, ""),
        "response_unit_shown": pretty_unit(rs.units.get(rs.response, "") or ""),
        "coding": {f: [float(v) for v in rs.coding[f]] for f in factors},
        "range": rng,
        "target": float(target) if np.isfinite(target) else None,
        "solve": solve if solve in factors else None,
        "side": side,
        "levels": list(LEVELS),
    }
    df = int(getattr(rs, "df_resid", 0) or 0)
    data["t"] = {f"{lv:g}": float(stats.t.ppf(0.5 + 0.5 * lv, df)) for lv in LEVELS} if df > 0 else {}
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
        })
    else:
        data.update(_grid(rs, rng, factors))
    return data


def _grid(rs, rng, factors) -> dict:
    """Predictions and 95 % intervals on a GRID^k lattice (kinds without a closed form)."""
    axes = [np.linspace(*rng[f], grid_points(len(factors))) for f in factors]
    mesh = np.meshgrid(*axes, indexing="ij")
    kw = {f: m.ravel() for f, m in zip(factors, mesh)}
    pred = np.asarray(rs.predict(**kw), float)
    out = {"kind": "grid", "axes": [a.tolist() for a in axes], "pred": _clean(pred)}
    for kind in ("confidence", "prediction"):
        try:
            lo, hi = rs.predict_interval(kind=kind, level=0.95, **kw)
            out[f"{kind}_lo"], out[f"{kind}_hi"] = _clean(lo), _clean(hi)
        except Exception:  # noqa: BLE001 - a kind without intervals: the profiler shows none
            pass
    out["levels"] = [0.95]
    return out


SCRIPT = r"""
(function () {
  const D = JSON.parse(document.getElementById('profiler-data').textContent);
  const F = D.factors, k = F.length;
  const mid = F.map(f => 0.5 * (D.coding[f][0] + D.coding[f][1]));
  const half = F.map(f => 0.5 * (D.coding[f][1] - D.coding[f][0]));
  const x = F.map((f, i) => mid[i]);
  const root = document.getElementById('profiler');
  const fmt = v => (v === null || !isFinite(v)) ? '\u2013' : Number(v.toPrecision(6)).toString();
  const tick = v => (v === null || !isFinite(v)) ? '\u2013' : Number(v.toPrecision(4)).toString();  // axis ends
  const RU = D.response_unit && D.response_unit !== '-' && D.response_unit !== '1' ? ' ' + D.response_unit_shown : '';
  function inv(eta) {
    if (D.transform === 'log') return Math.exp(eta);
    if (D.transform === 'boxcox') { const l = D.boxcox_lambda; return l === 0 ? Math.exp(eta) : Math.pow(l * eta + 1, 1 / l); }
    return eta;
  }
  function fwd(y) {
    if (D.transform === 'log') return Math.log(y);
    if (D.transform === 'boxcox') { const l = D.boxcox_lambda; return l === 0 ? Math.log(y) : (Math.pow(y, l) - 1) / l; }
    return y;
  }
  function terms(u) {
    return D.exponents.map(e => { let v = 1; for (let i = 0; i < k; i++) for (let p = 0; p < e[i]; p++) v *= u[i]; return v; });
  }
  function evalq(xs) {  // eta and the variance of the fit at natural values xs
    const u = xs.map((v, i) => (v - mid[i]) / half[i]);
    const t = terms(u);
    let eta = 0, var_ = 0;
    for (let j = 0; j < t.length; j++) {
      eta += D.params[j] * t[j];
      let r = 0; for (let m = 0; m < t.length; m++) r += D.cov[j][m] * t[m];
      var_ += t[j] * r;
    }
    return [eta, Math.max(var_, 0)];
  }
  function interp(name, xs) {  // multilinear interpolation on the grid
    const arr = D[name]; if (!arr) return NaN;
    const idx = [], w = [];
    for (let i = 0; i < k; i++) {
      const a = D.axes[i], n = a.length;
      let p = (xs[i] - a[0]) / (a[n - 1] - a[0]) * (n - 1);
      p = Math.min(Math.max(p, 0), n - 1 - 1e-12); const j = Math.floor(p);
      idx.push(j); w.push(p - j);
    }
    let s = 0;
    for (let c = 0; c < (1 << k); c++) {
      let off = 0, wt = 1;
      for (let i = 0; i < k; i++) {
        const b = (c >> i) & 1; wt *= b ? w[i] : 1 - w[i];
        off = off * D.axes[i].length + idx[i] + b;
      }
      if (wt) { const v = arr[off]; if (v === null) return NaN; s += wt * v; }
    }
    return s;
  }
  function predict(xs) {
    const kind = root.querySelector('#profiler-kind').value;
    const lv = root.querySelector('#profiler-level').value;
    if (D.kind === 'quadratic') {
      const [eta, v] = evalq(xs);
      const tq = D.t[lv];
      const sd = Math.sqrt(v + (kind === 'prediction' ? D.s2 : 0));
      return [inv(eta), tq === undefined ? NaN : inv(eta - tq * sd), tq === undefined ? NaN : inv(eta + tq * sd)];
    }
    return [interp('pred', xs), interp(kind + '_lo', xs), interp(kind + '_hi', xs)];
  }
  const TOL = 1e-12, EXTRAP = 1e-9;  // surrogate.inversion._ROOT_TOL, surrogate.base._EXTRAP_TOL
  const inR = r => r >= -1 - TOL && r <= 1 + TOL;
  function roots(a, b, c) {  // surrogate.inversion.quadratic_roots
    if (a === 0) return b !== 0 ? [-c / b, NaN] : [NaN, NaN];
    const disc = b * b - 4 * a * c;
    if (disc < 0) return [NaN, NaN];
    const q = -0.5 * (b + (b >= 0 ? 1 : -1) * Math.sqrt(disc));
    const x1 = q / a, x2 = q !== 0 ? c / q : 0;
    return [Math.min(x1, x2), Math.max(x1, x2)];
  }
  function limitCoded(a, b, c) {  // surrogate.inversion.limit_coded: first crossing of a u^2 + b u + c <= 0 from u = -1
    const fhi = a + b + c, flo = a - b + c;
    const [r1, r2] = roots(a, b, c);
    const distinct = !isNaN(r2) && r1 < r2;
    const up = a > 0 ? (distinct ? r2 : NaN) : a < 0 ? (distinct ? r1 : NaN) : (b > 0 ? r1 : NaN);
    const hiOk = fhi <= 0;
    const upIn = inR(up) && up < 1 && !(hiOk && up > 1 - TOL);
    let fv = Infinity;
    if (a > 0) { const v = -b / (2 * a); if (inR(v)) fv = c - b * b / (4 * a); }
    const fmin = Math.min(fhi, flo, fv);
    if (flo > 0) return [NaN, fmin <= 0 ? 4 : 3];
    return upIn ? [Math.min(Math.max(up, -1), 1), hiOk ? 2 : 0] : [1, 1];
  }
  function crossing(us, hs) {  // first crossing of the piecewise-linear h(u) <= 0 through (us, hs), us increasing
    if (hs.some(h => isNaN(h))) return [NaN, -1];
    if (hs[0] > 0) return [NaN, hs.some(h => h <= 0) ? 4 : 3];
    for (let j = 1; j < hs.length; j++) {
      if (hs[j] > 0) {
        const u = us[j - 1] + (us[j] - us[j - 1]) * (-hs[j - 1]) / (hs[j] - hs[j - 1]);
        return [u, hs[hs.length - 1] <= 0 ? 2 : 0];
      }
    }
    return [1, 1];
  }
  function limit() {  // rs.limit(solve, target, side) at the other sliders
    if (!D.solve || D.target === null) return null;
    const s = F.indexOf(D.solve);
    const m = D.side === 'lower' ? -1 : 1;  // the lower limit is the upper limit in the mirrored u -> -u
    let u, code;
    if (D.kind === 'quadratic') {
      const at = v => { const xs = x.slice(); xs[s] = mid[s] + half[s] * v; return evalq(xs)[0]; };
      const e0 = at(0), ep = at(1), em = at(-1);
      const g = fwd(D.target);
      [u, code] = limitCoded(0.5 * (ep + em) - e0, m * 0.5 * (ep - em), e0 - g);
    } else {
      // the interpolant is linear in the solve factor between its grid nodes: its crossing is exact
      const nodes = D.axes[s].map(v => m * (v - mid[s]) / half[s]).filter(v => v > -1 && v < 1);
      const us = [-1, ...nodes.sort((p, q) => p - q), 1];
      const hs = us.map(v => { const xs = x.slice(); xs[s] = mid[s] + half[s] * m * v; return interp('pred', xs) - D.target; });
      [u, code] = crossing(us, hs);
    }
    const names = D.side === 'lower' ? ['inside', 'all_feasible', 'low_feasible', 'none_feasible', 'high_infeasible']
                                     : ['inside', 'all_feasible', 'high_feasible', 'none_feasible', 'low_infeasible'];
    u = m * u;
    let value = mid[s] + half[s] * u;
    if (u === -1) value = D.coding[D.solve][0];
    if (u === 1) value = D.coding[D.solve][1];
    let status = code < 0 ? 'not available' : names[code];
    if (F.some((f, i) => i !== s && Math.abs((x[i] - mid[i]) / half[i]) > 1 + EXTRAP)) status = 'extrapolation';
    return {value: isFinite(u) ? value : NaN, status: status};
  }
  const W = 240, H = 150, PAD = 52;
  const NS = 'http://www.w3.org/2000/svg';
  const el = (n, a) => { const e = document.createElementNS(NS, n); for (const key in a) e.setAttribute(key, a[key]); return e; };
  function draw() {
    const N = 61;
    const curves = F.map((f, i) => {
      const [lo, hi] = D.range[f]; const pts = [];
      for (let j = 0; j < N; j++) { const xs = x.slice(); xs[i] = lo + (hi - lo) * j / (N - 1); pts.push([xs[i], ...predict(xs)]); }
      return pts;
    });
    let ymin = Infinity, ymax = -Infinity;
    curves.forEach(c => c.forEach(p => p.slice(1).forEach(v => { if (isFinite(v)) { ymin = Math.min(ymin, v); ymax = Math.max(ymax, v); } })));
    if (D.target !== null) { ymin = Math.min(ymin, D.target); ymax = Math.max(ymax, D.target); }
    const pad = 0.05 * (ymax - ymin || 1); ymin -= pad; ymax += pad;
    F.forEach((f, i) => {
      const svg = root.querySelector('#profiler-trace-' + i); svg.innerHTML = '';
      const [lo, hi] = D.range[f];
      const sx = v => PAD + (W - PAD - 6) * (v - lo) / (hi - lo), sy = v => 6 + (H - 26) * (ymax - v) / (ymax - ymin);
      svg.appendChild(el('rect', {x: PAD, y: 6, width: W - PAD - 6, height: H - 26, fill: 'none', stroke: '#bbb'}));
      const band = curves[i].filter(p => isFinite(p[2]) && isFinite(p[3]));
      if (band.length) {
        const d = band.map((p, j) => (j ? 'L' : 'M') + sx(p[0]) + ' ' + sy(p[3])).join(' ') + ' ' +
                  band.slice().reverse().map(p => 'L' + sx(p[0]) + ' ' + sy(p[2])).join(' ') + ' Z';
        svg.appendChild(el('path', {d: d, fill: '#2c6fbb', 'fill-opacity': 0.18, stroke: 'none'}));
      }
      svg.appendChild(el('path', {d: curves[i].map((p, j) => (j ? 'L' : 'M') + sx(p[0]) + ' ' + sy(p[1])).join(' '),
                                  fill: 'none', stroke: '#2c6fbb', 'stroke-width': 1.6}));
      if (D.target !== null) svg.appendChild(el('line', {x1: PAD, x2: W - 6, y1: sy(D.target), y2: sy(D.target), stroke: '#c0392b', 'stroke-dasharray': '4 3'}));
      svg.appendChild(el('line', {x1: sx(x[i]), x2: sx(x[i]), y1: 6, y2: H - 20, stroke: '#c00', 'stroke-width': 1}));
      const lab = (t, a) => { const e = el('text', a); e.textContent = t; svg.appendChild(e); };
      lab(tick(lo), {x: PAD, y: H - 6, 'font-size': 10});
      lab(tick(hi), {x: W - 6, y: H - 6, 'font-size': 10, 'text-anchor': 'end'});
      if (i === 0) { lab(tick(ymax), {x: PAD - 3, y: 14, 'font-size': 10, 'text-anchor': 'end'});
                     lab(tick(ymin), {x: PAD - 3, y: H - 22, 'font-size': 10, 'text-anchor': 'end'});
                     if (RU) lab('[' + RU.trim() + ']', {x: PAD - 3, y: 28, 'font-size': 9, 'text-anchor': 'end'}); }
    });
  }
  function update() {
    F.forEach((f, i) => { x[i] = parseFloat(root.querySelector('#profiler-slider-' + i).value);
                          root.querySelector('#profiler-value-' + i).textContent = fmt(x[i]); });
    const [y, lo, hi] = predict(x);
    root.querySelector('#profiler-prediction').textContent = fmt(y);
    root.querySelector('#profiler-lower').textContent = fmt(lo);
    root.querySelector('#profiler-upper').textContent = fmt(hi);
    const lim = limit();
    if (lim) { root.querySelector('#profiler-limit').textContent = fmt(lim.value);
               root.querySelector('#profiler-limit-status').textContent = lim.status; }
    draw();
  }
  root.querySelectorAll('input, select').forEach(e => e.addEventListener('input', update));
  root.querySelectorAll('select').forEach(e => e.addEventListener('change', update));
  window.profilerUpdate = update;
  update();
})();
"""


def profiler_html(rs, target: float, solve: str | None, side: str = "upper", design=None, note: str = "") -> str:
    """The profiler's HTML: sliders, readouts, one trace per factor, the data and the script.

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
        n = len(data["axes"][i]) if data["kind"] != "quadratic" else 0
        step = (hi - lo) / slider_steps(data["kind"], n)
        cells.append(
            f'<div class="prof-cell"><svg id="profiler-trace-{i}" width="240" height="150" role="img" '
            f'aria-label="{name(rs.response)} against {name(f)}"></svg>'
            f'<label>{name(f)} = <b id="profiler-value-{i}"></b>{unit(data["units"][f])}<br>'
            f'<input type="range" id="profiler-slider-{i}" data-factor="{html.escape(f)}" min="{lo!r}" '
            f'max="{hi!r}" step="{step!r}" value="{c!r}"></label></div>')
    lv = "".join(f'<option value="{v:g}"{" selected" if v == 0.95 else ""}>{v * 100:g} %</option>'
                 for v in data["levels"])
    limit = ""
    if data["solve"] and data["target"] is not None:
        word = "largest" if side == "upper" else "smallest"
        how_lim = "rs.limit" if data["kind"] == "quadratic" else "rs.limit of the interpolated prediction"
        limit = (f'<p>{html.escape(word.capitalize())} {name(data["solve"])} with the predicted '
                 f'{name(rs.response)} at or below {data["target"]:g}{ru} at the other sliders '
                 f'({how_lim}): <b id="profiler-limit"></b>{unit(data["units"][data["solve"]])} '
                 f'(status <span id="profiler-limit-status"></span>; its own slider does not change it).</p>')
    kind = str(getattr(rs, "kind", "") or "this surrogate")
    how = ("Exact: the page computes the fitted quadratic from its coefficients in coded units, and the "
           "interval from the coefficients' covariance s²(X'X)⁻¹, s² and the t quantile of the residual "
           "degrees of freedom, as rs.predict and rs.predict_interval do."
           if data["kind"] == "quadratic" else
           f"Approximate: the {kind} surrogate has no closed form, so the page interpolates (multilinear) a "
           f"grid of {len(data['axes'][0])} points per factor of its predictions and 95 % intervals computed "
           "when the report was written; the numbers are exact on the grid's nodes (the sliders step onto "
           "them) and between nodes off by at most h²/8 times the curvature along each factor, h the "
           "node spacing.")
    return (
        '<div id="profiler" class="profiler">' + (f'<p id="profiler-surrogate">{note}</p>' if note else "") +
        f'<p>Predicted {name(rs.response)}: <b id="profiler-prediction"></b>{ru}, '
        f'<select id="profiler-level" aria-label="interval level">{lv}</select> '
        '<select id="profiler-kind" aria-label="interval kind"><option value="confidence">confidence interval of '
        'the mean</option><option value="prediction">prediction interval of a new run</option></select> '
        f'<span id="profiler-lower"></span> to <span id="profiler-upper"></span>{ru}.</p>{limit}'
        f'<div class="prof-grid">{"".join(cells)}</div>'
        f'<p class="meta">Each panel: the predicted {name(rs.response)} (line) and its interval (band) '
        'against one factor with the others at their sliders; the red line marks the current setting, the '
        f'dashed line the target; all panels share one response scale. {html.escape(how)}</p>'
        f'<script type="application/json" id="profiler-data">{_safe_json(data)}</script>'
        f'<script id="profiler-code">{SCRIPT}</script></div>'
    )

