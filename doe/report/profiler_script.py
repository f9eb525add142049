"""The prediction profiler's JavaScript: it reads the page's profiler data and answers every slider move.

It evaluates the surrogate the data describe (a quadratic's coefficients and
covariance, a GP's training inputs and factors, a maximum's components, or a
grid of predictions), inverts it for the solve factor's limit as ``rs.limit``
does, and draws the response traces; :mod:`doe.report.profiler` writes the data
and embeds this script beside them.
"""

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
  const coded = xs => xs.map((v, i) => (v - mid[i]) / half[i]);
  // -- the fitted model itself (surrogate.base.Surrogate.evaluable): quadratic, GP, maximum of them
  function inv(M, eta) {
    if (M.transform === 'log') return Math.exp(eta);
    if (M.transform === 'boxcox') { const l = M.boxcox_lambda; return l === 0 ? Math.exp(eta) : Math.pow(l * eta + 1, 1 / l); }
    return eta;
  }
  function fwd(M, y) {
    if (M.transform === 'log') return Math.log(y);
    if (M.transform === 'boxcox') { const l = M.boxcox_lambda; return l === 0 ? Math.log(y) : (Math.pow(y, l) - 1) / l; }
    return y;
  }
  function quadEtaVar(M, u) {  // eta and the variance of the fit x' C x at coded u
    const t = M.exponents.map(e => { let v = 1; for (let i = 0; i < k; i++) for (let p = 0; p < e[i]; p++) v *= u[i]; return v; });
    let eta = 0, var_ = 0;
    for (let j = 0; j < t.length; j++) {
      eta += M.params[j] * t[j];
      let r = 0; for (let m = 0; m < t.length; m++) r += M.cov[j][m] * t[m];
      var_ += t[j] * r;
    }
    return [eta, Math.max(var_, 0)];
  }
  function gpMeanStd(M, u, wantStd) {  // surrogate._gp_kernel._Posterior: Matern 5/2 on length-scaled inputs
    const n = M.alpha.length, K = new Array(n);
    const z = u.map((v, i) => v / M.length_scale[i]);
    let mean = 0;
    for (let j = 0; j < n; j++) {
      const r = M.train[j]; let d2 = 0;
      for (let i = 0; i < k; i++) { const e = z[i] - r[i]; d2 += e * e; }
      const q = Math.sqrt(5) * Math.sqrt(d2);
      K[j] = M.constant * (1 + q + q * q / 3) * Math.exp(-q);
      mean += K[j] * M.alpha[j];
    }
    mean = M.y_std * mean + M.y_mean;
    if (!wantStd) return [mean, NaN];
    const V = new Array(n); let ss = 0;  // V = L^-1 K (forward substitution)
    for (let j = 0; j < n; j++) {
      let t = K[j]; const Lj = M.L[j];
      for (let m = 0; m < j; m++) t -= Lj[m] * V[m];
      V[j] = t / Lj[j]; ss += V[j] * V[j];
    }
    const v = Math.max(M.constant - ss, 0);
    return [mean, Math.sqrt(v * M.y_std * M.y_std)];
  }
  function mPred(M, u) {
    if (M.type === 'quadratic') return inv(M, quadEtaVar(M, u)[0]);
    if (M.type === 'gp') return gpMeanStd(M, u, false)[0];
    return Math.max(...M.parts.map(P => mPred(P, u)));
  }
  function mInterval(M, u, kind, lv) {
    if (M.type === 'quadratic') {
      const [eta, v] = quadEtaVar(M, u), q = M.q2[lv];
      if (q === undefined) return [NaN, NaN];
      const h = q * Math.sqrt(v + (kind === 'prediction' ? M.s2 : 0));
      return [inv(M, eta - h), inv(M, eta + h)];
    }
    if (M.type === 'gp') {
      const [m, sd] = gpMeanStd(M, u, true);
      const h = M.q2[lv] * Math.sqrt(sd * sd + (kind === 'prediction' ? M.noise : 0));
      return [m - h, m + h];
    }
    const ends = M.parts.map(P => mInterval(P, u, kind, lv));  // each part at the Bonferroni level
    return [Math.max(...ends.map(e => e[0])), Math.max(...ends.map(e => e[1]))];
  }
  function mBound(M, u, lv) {  // the one-sided upper prediction bound behind rs.limit(confidence=lv)
    if (M.type === 'quadratic') {
      const [eta, v] = quadEtaVar(M, u), q = M.q1[lv];
      return q === undefined ? NaN : inv(M, eta + q * Math.sqrt(v + M.s2));
    }
    if (M.type === 'gp') { const [m, sd] = gpMeanStd(M, u, true); return m + M.q1[lv] * Math.sqrt(sd * sd + M.noise); }
    return Math.max(...M.parts.map(P => mBound(P, u, lv)));
  }
  // -- the grid of a kind with no description: multilinear interpolation
  function interp(name, xs) {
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
  const ivKind = () => root.querySelector('#profiler-kind').value;
  const ivLevel = () => root.querySelector('#profiler-level').value;
  function predict(xs) {  // [prediction, interval low, interval high] at natural xs
    if (D.kind === 'grid') return [interp('pred', xs), interp(ivKind() + '_lo', xs), interp(ivKind() + '_hi', xs)];
    const u = coded(xs);
    return [mPred(D.model, u), ...mInterval(D.model, u, ivKind(), ivLevel())];
  }
  const TOL = 1e-12, EXTRAP = 1e-9;  // surrogate.inversion._ROOT_TOL, surrogate._query_inputs._EXTRAP_TOL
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
  const GRID = 129;  // surrogate.inversion.SCAN_GRID: scan, then the bracketing cell to 1e-13 coded
  function scanCrossing(h) {  // surrogate.inversion.first_crossing of h(v) <= 0 from v = -1
    const grid = Array.from({length: GRID}, (_, j) => -1 + 2 * j / (GRID - 1));
    const ok = grid.map(v => h(v) <= 0);
    if (!ok[0]) return [NaN, ok.some(o => o) ? 4 : 3];
    const bad = ok.indexOf(false);
    if (bad < 0) return [1, 1];
    let a = grid[bad - 1], b = grid[bad];
    while (b - a > 1e-13) { const m = 0.5 * (a + b); if (h(m) <= 0) a = m; else b = m; }
    return [a, ok[GRID - 1] ? 2 : 0];  // the bracket's feasible end, as rs.limit returns it
  }
  function limit(level) {  // rs.limit(solve, target, side[, confidence=level]) at the other sliders
    if (!D.solve || D.target === null) return null;
    const s = F.indexOf(D.solve);
    const m = D.side === 'lower' ? -1 : 1;  // the lower limit is the upper limit in the mirrored u -> -u
    const uAt = v => { const u = coded(x); u[s] = m * v; return u; };
    let u, code;
    if (D.kind === 'grid') {
      if (level) return null;
      // the interpolant is linear in the solve factor between its grid nodes: its crossing is exact
      const nodes = D.axes[s].map(v => m * (v - mid[s]) / half[s]).filter(v => v > -1 && v < 1);
      const us = [-1, ...nodes.sort((p, q) => p - q), 1];
      const hs = us.map(v => { const xs = x.slice(); xs[s] = mid[s] + half[s] * m * v; return interp('pred', xs) - D.target; });
      [u, code] = crossing(us, hs);
    } else if (level) {
      [u, code] = scanCrossing(v => mBound(D.model, uAt(v), level) - D.target);
    } else if (D.kind === 'quadratic') {
      const e = v => { const u = coded(x); u[s] = v; return quadEtaVar(D.model, u)[0]; };
      const e0 = e(0), ep = e(1), em = e(-1);
      [u, code] = limitCoded(0.5 * (ep + em) - e0, m * 0.5 * (ep - em), e0 - fwd(D.model, D.target));
    } else {
      [u, code] = scanCrossing(v => mPred(D.model, uAt(v)) - D.target);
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
  const extrap = () => { const c = root.querySelector('#profiler-extrapolate'); return !!(c && c.checked); };
  const rangeOf = f => (extrap() ? D.range_extrap : D.range)[f];
  function draw() {
    const N = 61;
    const curves = F.map((f, i) => {
      const [lo, hi] = rangeOf(f); const pts = [];
      for (let j = 0; j < N; j++) { const xs = x.slice(); xs[i] = lo + (hi - lo) * j / (N - 1); pts.push([xs[i], ...predict(xs)]); }
      return pts;
    });
    let ymin = Infinity, ymax = -Infinity;
    curves.forEach(c => c.forEach(p => p.slice(1).forEach(v => { if (isFinite(v)) { ymin = Math.min(ymin, v); ymax = Math.max(ymax, v); } })));
    if (D.target !== null) { ymin = Math.min(ymin, D.target); ymax = Math.max(ymax, D.target); }
    const pad = 0.05 * (ymax - ymin || 1); ymin -= pad; ymax += pad;
    if (D.nonnegative) ymin = Math.max(ymin, 0);  // a response that is never negative keeps a physical axis
    F.forEach((f, i) => {
      const svg = root.querySelector('#profiler-trace-' + i); svg.innerHTML = '';
      const [lo, hi] = rangeOf(f);
      const sx = v => PAD + (W - PAD - 6) * (v - lo) / (hi - lo);
      const sy = v => 6 + (H - 26) * (ymax - Math.min(Math.max(v, ymin), ymax)) / (ymax - ymin);
      svg.appendChild(el('rect', {x: PAD, y: 6, width: W - PAD - 6, height: H - 26, fill: 'none', stroke: '#bbb'}));
      if (extrap()) {  // the design range inside the widened axis
        const [a, b] = D.range[f];
        svg.appendChild(el('rect', {x: sx(a), y: 6, width: sx(b) - sx(a), height: H - 26, fill: '#2c6fbb', 'fill-opacity': 0.05, stroke: 'none'}));
      }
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
  const set = (id, t) => { const e = root.querySelector('#' + id); if (e) e.textContent = t; };
  function update(ev) {
    const typed = ev && ev.target && ev.target.classList && ev.target.classList.contains('prof-typed');
    F.forEach((f, i) => {
      const sl = root.querySelector('#profiler-slider-' + i), box = root.querySelector('#profiler-typed-' + i);
      const [lo, hi] = rangeOf(f);
      sl.min = lo; sl.max = hi;
      if (typed && ev.target === box && box.value !== '' && isFinite(parseFloat(box.value))) {
        x[i] = Math.min(Math.max(parseFloat(box.value), lo), hi);  // a typed value is used as typed, within the range
        sl.value = x[i];
      } else {
        x[i] = parseFloat(sl.value);
        if (x[i] < lo || x[i] > hi) { x[i] = Math.min(Math.max(x[i], lo), hi); sl.value = x[i]; }
      }
      if (!(typed && ev.target === box)) box.value = Number(x[i].toPrecision(8));
      set('profiler-value-' + i, fmt(x[i]));
    });
    const [y, lo, hi] = predict(x);
    set('profiler-prediction', fmt(y)); set('profiler-lower', fmt(lo)); set('profiler-upper', fmt(hi));
    const state = {x: x.slice(), y: y, lo: lo, hi: hi};
    const lim = limit(null);
    if (lim) {
      set('profiler-limit', fmt(lim.value)); set('profiler-limit-status', lim.status);
      const cons = limit(ivLevel());
      set('profiler-limit-conservative', cons ? fmt(cons.value) : '\u2013');
      const safe = (D.safe_margin === null || !isFinite(lim.value)) ? NaN
                 : lim.value * (D.side === 'lower' ? 1 + D.safe_margin : 1 - D.safe_margin);
      set('profiler-limit-safe', fmt(safe));
      Object.assign(state, {limit: lim.value, status: lim.status, conservative: cons ? cons.value : NaN, safe: safe});
    }
    window.profilerState = state;
    draw();
  }
  root.querySelectorAll('input, select').forEach(e => e.addEventListener('input', update));
  root.querySelectorAll('select, input[type=checkbox], input.prof-typed').forEach(e => e.addEventListener('change', update));
  window.profilerUpdate = update;
  update();
})();
"""
