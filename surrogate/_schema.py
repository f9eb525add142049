"""Checks of a surrogate file's document before it is used (docs/surrogate.md, "JSON file format").

A hand-edited or damaged ``surrogate.json`` must never give a confident wrong
answer nor an unexplained exception: every field the surrogate reads is checked
for its type, shape and range here, and the first problem is one line naming the
field by its path (``model.df_resid``, ``factors[1].low``). Unknown extra fields
are ignored (newer files may carry more). :func:`check_common` covers what every
kind shares; :func:`check_quadratic` and :func:`check_gp` the kinds' models.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from surrogate._polynomial import MODEL_ORDERS
from surrogate.errors import SurrogateError

TRANSFORMS = (None, "log", "boxcox")
# Box-Cox lambda is searched on [-3, 3] (surrogate._fit); a fitted file stays inside.
BOXCOX_RANGE = (-3.0, 3.0)
# exp() of a larger model-scale value overflows a float.
_EXP_MAX = 709.0
_VALIDATION_KEYS = ("n", "n_dropped", "rmse", "max_abs_error", "mean_abs_error", "r2",
                    "rmse_pct_of_range", "max_abs_error_pct_of_range")


def _show(v) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


#: most training runs a Gaussian process is fitted to or loaded with: its n x n kernel and the
#: copies scikit-learn makes of it take about 4 n^2 x 8 bytes (0.8 GB at this bound)
MAX_GP_POINTS = 5_000

#: largest |coded input| of a GP's training run a document may hold: a run of a study lies
#: within its factors' ranges (|x| <= 1) or an axial distance beyond them
MAX_GP_CODED = 1e6

#: largest |value| a factor or response column may hold: its squares and their sums stay finite
#: (the table's reader, surrogate._data, and a GP document's training responses)
MAX_MAGNITUDE = 1e150


def gp_size_error(n: int, what: str) -> str:
    """Why ``n`` training runs are too many for a Gaussian process (one line)."""
    return (f"{what}: {n:,} training runs; a Gaussian process takes at most {MAX_GP_POINTS:,} "
            f"(its {n:,} x {n:,} kernel alone would take {n * n * 8 / 2**30:,.1f} GiB)")


def _fail(path: str, what: str, v=...) -> None:
    got = "" if v is ... else f", got {_show(v)}"
    raise SurrogateError(f"{path} {what}{got}")


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def obj(doc, path: str) -> Mapping:
    """``doc`` as a JSON object, else a one-line error naming ``path``."""
    if not isinstance(doc, Mapping):
        _fail(path, "must be an object", doc)
    return doc


def key(doc: Mapping, name: str, path: str):
    """``doc[name]``, or an error naming the missing field ``path.name``."""
    if name not in doc:
        raise SurrogateError(f"{_join(path, name)} is missing")
    return doc[name]


def _join(path: str, name) -> str:
    if isinstance(name, int):
        return f"{path}[{name}]"
    return f"{path}.{name}" if path else str(name)


def number(v, path: str, *, finite: bool = True, nullable: bool = False, low=None,
           positive: bool = False) -> float:
    """A JSON number (``null`` = NaN when ``nullable``), finite and in range."""
    if v is None and nullable:
        return float("nan")
    if not _is_number(v):
        _fail(path, "must be a number" + (" or null" if nullable else ""), v)
    x = float(v)
    if finite and not math.isfinite(x):
        _fail(path, "must be a finite number", v)
    if low is not None and not x >= low:
        _fail(path, f"must be >= {low:g}", v)
    if positive and not x > 0:
        _fail(path, "must be > 0", v)
    return x


def integer(v, path: str, *, low: int | None = 0) -> int:
    """A JSON integer (not a boolean, not a float) >= ``low``."""
    if not isinstance(v, int) or isinstance(v, bool):
        _fail(path, "must be an integer" + (f" >= {low}" if low is not None else ""), v)
    if low is not None and v < low:
        _fail(path, f"must be an integer >= {low}", v)
    return int(v)


def text(v, path: str, *, nullable: bool = False, nonempty: bool = False) -> str | None:
    if v is None and nullable:
        return None
    if not isinstance(v, str):
        _fail(path, "must be a string" + (" or null" if nullable else ""), v)
    if nonempty and not v:
        _fail(path, "must not be empty")
    return v


def array(v, path: str, shape: tuple, *, nullable_items: bool = False) -> np.ndarray:
    """A (nested) list of numbers of exactly ``shape`` (None in ``shape``: any length)."""

    def walk(x, p, dims):
        if not dims:
            return number(x, p, nullable=nullable_items)
        if not isinstance(x, list):
            _fail(p, "must be a list", x)
        if dims[0] is not None and len(x) != dims[0]:
            _fail(p, f"must have {dims[0]} entries", f"{len(x)} entries")
        return [walk(item, _join(p, i), dims[1:]) for i, item in enumerate(x)]

    out = np.array(walk(v, path, list(shape)), dtype=float)
    if out.size == 0:  # np.array([]) loses the trailing dimensions
        out = out.reshape([0 if d is None else d for d in shape])
    return out


#: the columns of each table of a response-surface document that the code reads (what
#: :func:`surrogate.fit` writes); a hand-edited file may add columns, not drop or rename these
TABLE_COLUMNS = {
    "coefficients": ("coef", "std_err", "t", "p_value", "ci_low", "ci_high"),
    "natural_coefficients": ("coef", "std_err", "t", "p_value", "ci_low", "ci_high"),
    "anova": ("sum_sq", "df", "mean_sq", "F", "p_value"),
    "influence": ("observed", "fitted", "residual", "leverage", "cooks_d", "studentized",
                  "studentized_external"),
}


def table(v, path: str, names: bool = False, required: tuple[str, ...] = ()) -> None:
    """A table ``{"index", "columns", "data"}`` of numbers or nulls, consistent shapes.

    ``names``: the index names things (terms, sources of variation), so it is strings only.
    ``required``: columns it must have (the code reads them); column names are distinct.
    """
    obj(v, path)
    index = key(v, "index", path)
    columns = key(v, "columns", path)
    if names:
        if not isinstance(index, list) or not all(isinstance(i, str) for i in index):
            _fail(_join(path, "index"), "must be a list of strings (term names)", index)
    elif not isinstance(index, list) or not all(isinstance(i, (int, str)) and not isinstance(i, bool)
                                                for i in index):
        _fail(_join(path, "index"), "must be a list of integers or strings", index)
    if not isinstance(columns, list) or not all(isinstance(c, str) for c in columns):
        _fail(_join(path, "columns"), "must be a list of strings", columns)
    if len(set(columns)) != len(columns):
        _fail(_join(path, "columns"), "names a column twice", columns)
    missing = [c for c in required if c not in columns]
    if missing:
        _fail(_join(path, "columns"), f"must include {', '.join(map(repr, required))} "
              f"(missing {', '.join(map(repr, missing))})", columns)
    array(key(v, "data", path), _join(path, "data"), (len(index), len(columns)), nullable_items=True)


def check_common(doc: Mapping) -> tuple[list[str], dict]:
    """What every kind's document shares: response, factors, provenance, question, validation.

    Returns
    -------
    factors : list of str
    response : dict
    """
    from surrogate.base import SIDES

    resp = obj(key(doc, "response", ""), "response")
    name = text(key(resp, "name", "response"), "response.name", nonempty=True)
    if "unit" in resp:
        text(resp["unit"], "response.unit", nullable=True)
    rng = array(key(resp, "observed_range", "response"), "response.observed_range", (2,))
    if not rng[0] <= rng[1]:
        _fail("response.observed_range", "must be [min, max] with min <= max", resp["observed_range"])

    facs = key(doc, "factors", "")
    if not isinstance(facs, list) or not facs:
        _fail("factors", "must be a non-empty list", facs)
    names = []
    for i, f in enumerate(facs):
        p = _join("factors", i)
        obj(f, p)
        n = text(key(f, "name", p), _join(p, "name"), nonempty=True)
        if n in names:
            _fail(_join(p, "name"), "repeats an earlier factor", n)
        if n == name:
            _fail(_join(p, "name"), "is the response's name", n)
        names.append(n)
        if "unit" in f:
            text(f["unit"], _join(p, "unit"), nullable=True)
        lo = number(key(f, "low", p), _join(p, "low"))
        hi = number(key(f, "high", p), _join(p, "high"))
        if not lo < hi:
            raise SurrogateError(f"{p} ({n!r}) needs low < high, got low = {lo!r}, high = {hi!r}")

    if "coding" in doc and doc["coding"] is not None:
        coding = obj(doc["coding"], "coding")
        if "source" in coding:
            text(coding["source"], "coding.source")
    if "study_hash" in doc:
        text(doc["study_hash"], "study_hash", nullable=True)
    if doc.get("created") is not None:
        obj(doc["created"], "created")
    q = doc.get("question")
    if q is not None:
        obj(q, "question")
        if q.get("target") is not None:
            number(q["target"], "question.target")
        if q.get("side") is not None and q["side"] not in SIDES:
            _fail("question.side", "must be 'upper', 'lower' or null", q["side"])
        if q.get("solve") is not None and q["solve"] not in names:
            _fail("question.solve", f"must be a factor ({', '.join(map(repr, names))}) or null", q["solve"])
        if q.get("tune") is not None and (q["tune"] not in names or q["tune"] == q.get("solve")):
            _fail("question.tune", f"must be a factor other than solve ({', '.join(map(repr, names))}) or null",
                  q["tune"])
        for k in ("response", "unit"):
            if q.get(k) is not None:
                text(q[k], _join("question", k))
        if q.get("response") not in (None, name):
            _fail("question.response", f"must be the fitted response {name!r}", q["response"])
    v = doc.get("validation")
    if v is not None:
        obj(v, "validation")
        for k in _VALIDATION_KEYS:
            p = _join("validation", k)
            if k in ("n", "n_dropped"):
                integer(key(v, k, "validation"), p)
            else:
                number(key(v, k, "validation"), p, nullable=True)
    lc = doc.get("limit_check")
    if lc is not None and not isinstance(lc, list):
        _fail("limit_check", "must be a list or null", lc)
    return names, resp


def _check_boxcox_inverse(lam: float, bound: float, exps: np.ndarray, params: np.ndarray) -> None:
    """Refuse a Box-Cox model whose back-transform is undefined or overflows in the design range.

    The back-transform is exp(eta) at lambda = 0 and (lambda eta + 1)^(1/lambda) otherwise,
    defined only where lambda eta + 1 > 0. |eta| <= ``bound`` in the coded cube; when that
    alone does not settle it, eta is evaluated on a grid of the cube (5 levels per factor up
    to 5 factors, 3 up to 7, its corners and centre beyond).
    """
    if lam == 0.0:
        if bound > _EXP_MAX:
            _fail("model.coefficients_coded", "overflow: exp() of the Box-Cox (lambda = 0) predictions "
                                              "is not finite")
        return
    if abs(lam) * bound < 1.0 and math.log1p(abs(lam) * bound) / abs(lam) <= _EXP_MAX:
        return
    import itertools

    k = exps.shape[1]
    levels = (np.linspace(-1, 1, 5) if k <= 5 else np.linspace(-1, 1, 3) if k <= 7 else np.array([-1.0, 1.0]))
    pts = np.array(list(itertools.product(levels, repeat=k)) + [[0.0] * k])
    with np.errstate(all="ignore"):
        eta = np.prod(pts[:, None, :] ** exps[None, :, :], axis=2) @ params
        base = lam * eta + 1.0
        y = np.exp(np.log(np.where(base > 0, base, np.nan)) / lam)
    if not np.all(base > 0):
        _fail("response.boxcox_lambda", "is not consistent with the coefficients: the back-transform "
                                        "(lambda eta + 1)^(1/lambda) is undefined (lambda eta + 1 <= 0) "
                                        "in the design range", lam)
    if not np.all(np.isfinite(y)):
        _fail("model.coefficients_coded", "overflow: the Box-Cox back-transform of the predictions is not "
                                          "finite in the design range")


def check_quadratic(doc: Mapping) -> None:
    """The quadratic kind's model, statistics and tables (see :func:`check_common`)."""
    factors, resp = check_common(doc)
    k = len(factors)
    transform = _check_transform(resp)
    model = obj(key(doc, "model", ""), "model")
    m = _check_model(model, resp, k, transform)
    red = model.get("reduction")
    if red is not None:
        _check_reduction(red)
    order = model.get("order", "quadratic")
    if order not in MODEL_ORDERS:
        _fail("model.order", f"must be one of {', '.join(map(repr, MODEL_ORDERS))}", order)
    blocks = model.get("blocks")
    if blocks is not None:
        _check_blocks(blocks, m)

    for t in ("coefficients", "natural_coefficients", "anova", "influence"):
        table(key(doc, t, ""), t, names=t != "influence",  # influence: one row per run
              required=TABLE_COLUMNS[t])
    if "anova_sequential" in doc:
        table(doc["anova_sequential"], "anova_sequential", names=True, required=TABLE_COLUMNS["anova"])
    _check_statistics(doc)
    _check_canonical(doc, factors, k)


def _check_transform(resp: Mapping):
    """The response's transform and its Box-Cox lambda; returns the transform."""
    transform = resp.get("transform")
    if transform not in TRANSFORMS:
        _fail("response.transform", "must be null, 'log' or 'boxcox'", transform)
    lam = resp.get("boxcox_lambda")
    if transform == "boxcox":
        lam = number(lam, "response.boxcox_lambda")
        if not BOXCOX_RANGE[0] <= lam <= BOXCOX_RANGE[1]:
            _fail("response.boxcox_lambda", f"must lie in [{BOXCOX_RANGE[0]:g}, {BOXCOX_RANGE[1]:g}]", lam)
    elif lam is not None:
        number(lam, "response.boxcox_lambda")
    return transform


def _check_model(model: Mapping, resp: Mapping, k: int, transform) -> int:
    """The model's terms, coefficients and covariance, finite over the design range; returns the term count."""
    exps = key(model, "exponents", "model")
    if not isinstance(exps, list) or not exps:
        _fail("model.exponents", "must be a non-empty list of terms", exps)
    for i, row in enumerate(exps):
        p = _join("model.exponents", i)
        if not isinstance(row, list) or len(row) != k:
            _fail(p, f"must list {k} exponents (one per factor)", row)
        for j, e in enumerate(row):
            integer(e, _join(p, j))
    if len({tuple(r) for r in exps}) != len(exps):
        _fail("model.exponents", "lists a term twice")
    m = len(exps)
    terms = key(model, "terms", "model")
    if not isinstance(terms, list) or len(terms) != m or not all(isinstance(t, str) for t in terms):
        _fail("model.terms", f"must be a list of {m} names (one per term)", terms)
    params = array(key(model, "coefficients_coded", "model"), "model.coefficients_coded", (m,))
    cov = array(key(model, "covariance_coded", "model"), "model.covariance_coded", (m, m))
    d = np.diag(cov)
    if np.any(d < 0):
        j = int(np.flatnonzero(d < 0)[0])
        _fail(f"model.covariance_coded[{j}][{j}]", "is a variance and must be >= 0", float(d[j]))
    with np.errstate(over="ignore"):  # an overflow is what this checks for
        bound = float(np.sum(np.abs(params)))  # largest |model-scale value| in the coded cube
        cov_sum = float(np.sum(np.abs(cov)))
    if not math.isfinite(bound) or not math.isfinite(cov_sum):
        _fail("model.coefficients_coded", "overflow: the predictions are not finite in the design range")
    if transform == "log" and bound > _EXP_MAX:
        _fail("model.coefficients_coded", "overflow: exp() of the log-scale predictions is not finite")
    if transform == "boxcox":
        _check_boxcox_inverse(float(resp["boxcox_lambda"]), bound, np.asarray(exps, dtype=int), params)
    number(key(model, "residual_variance", "model"), "model.residual_variance", low=0.0)
    integer(key(model, "df_resid", "model"), "model.df_resid")
    return m


def _check_reduction(red) -> None:
    """A backward elimination's record: the terms removed with their p-values, and its alpha."""
    obj(red, "model.reduction")
    removed = red.get("removed", [])
    if not isinstance(removed, list):
        _fail("model.reduction.removed", "must be a list", removed)
    for i, r in enumerate(removed):
        p = _join("model.reduction.removed", i)
        obj(r, p)
        text(key(r, "term", p), _join(p, "term"))
        number(key(r, "p_value", p), _join(p, "p_value"), nullable=True)
    number(key(red, "alpha", "model.reduction"), "model.reduction.alpha")


def _check_statistics(doc: Mapping) -> None:
    """The fit's statistics: counts, the R²s and errors, lack of fit, scale, replicates."""
    st = obj(key(doc, "statistics", ""), "statistics")
    for s in ("n", "p", "df_resid"):
        integer(key(st, s, "statistics"), _join("statistics", s))
    for s in ("r2", "adj_r2", "pred_r2", "press", "rmse", "mean", "cv_percent", "f_value", "f_pvalue"):
        number(key(st, s, "statistics"), _join("statistics", s), nullable=True)
    if "alpha" in st:
        number(st["alpha"], "statistics.alpha", nullable=True)
    if "n_dropped" in st:
        integer(st["n_dropped"], "statistics.n_dropped")
    text(key(st, "lack_of_fit_note", "statistics"), "statistics.lack_of_fit_note")
    lof = st.get("lack_of_fit")
    if lof is not None:
        obj(lof, "statistics.lack_of_fit")
        for s in ("F", "p_value"):
            number(key(lof, s, "statistics.lack_of_fit"), _join("statistics.lack_of_fit", s), nullable=True)
    if "scale" in st:
        text(st["scale"], "statistics.scale")
    for s in ("replicates",):
        if st.get(s) is not None:
            obj(st[s], _join("statistics", s))


def _check_canonical(doc: Mapping, factors, k: int) -> None:
    """The canonical analysis: stationary point, eigen-system, kind, whether it lies inside."""
    can = obj(key(doc, "canonical", ""), "canonical")
    for s in ("stationary_coded", "stationary_natural"):
        sp = obj(key(can, s, "canonical"), _join("canonical", s))
        for f in factors:
            number(key(sp, f, _join("canonical", s)), _join(_join("canonical", s), f), nullable=True)
    array(key(can, "eigenvalues", "canonical"), "canonical.eigenvalues", (k,))
    array(key(can, "eigenvectors", "canonical"), "canonical.eigenvectors", (k, k))
    text(key(can, "kind", "canonical"), "canonical.kind")  # maximum, minimum, saddle, ridge, ...
    if not isinstance(key(can, "inside", "canonical"), bool):
        _fail("canonical.inside", "must be true or false", can["inside"])
    if "note" in can:
        text(can["note"], "canonical.note")
    if "predicted" in can:
        number(can["predicted"], "canonical.predicted", nullable=True)


def _check_blocks(blocks, m: int) -> None:
    """``model.blocks``: the block column, its levels and the full (terms + effects) fit."""
    p = "model.blocks"
    obj(blocks, p)
    text(key(blocks, "column", p), _join(p, "column"), nonempty=True)
    levels = key(blocks, "levels", p)
    if (not isinstance(levels, list) or len(levels) < 2 or not all(isinstance(v, str) for v in levels)
            or len(set(levels)) != len(levels)):
        _fail(_join(p, "levels"), "must list at least 2 distinct block labels (strings)", levels)
    full = m + len(levels) - 1
    array(key(blocks, "params_full", p), _join(p, "params_full"), (full,))
    cov = array(key(blocks, "covariance_full", p), _join(p, "covariance_full"), (full, full))
    d = np.diag(cov)
    if np.any(d < 0):
        j = int(np.flatnonzero(d < 0)[0])
        _fail(f"{p}.covariance_full[{j}][{j}]", "is a variance and must be >= 0", float(d[j]))
    at = blocks.get("at")
    if at is not None and at not in levels:
        _fail(_join(p, "at"), "must be null or one of the levels", at)


def check_gp(doc: Mapping, *, constant_bounds, length_bounds) -> None:
    """The GP kind's state: hyperparameters inside the kernel's bounds, finite training data."""
    factors, _ = check_common(doc)
    k = len(factors)
    model = obj(key(doc, "model", ""), "model")
    theta = array(key(model, "theta", "model"), "model.theta", (1 + k,))
    lows = np.log([constant_bounds[0]] + [length_bounds[0]] * k)
    highs = np.log([constant_bounds[1]] + [length_bounds[1]] * k)
    tol = 1e-9
    for i, (t, lo, hi) in enumerate(zip(theta, lows, highs)):
        if not lo - tol <= t <= hi + tol:
            _fail(f"model.theta[{i}]", f"must lie in the kernel's bounds [{lo:.4g}, {hi:.4g}] (log scale)",
                  float(t))
    number(key(model, "nugget", "model"), "model.nugget", positive=True)
    if key(model, "normalize_y", "model") is not True:
        _fail("model.normalize_y", "must be true (the only form this hobm-doe fits)", model["normalize_y"])
    integer(key(model, "restarts", "model"), "model.restarts")
    integer(key(model, "random_state", "model"), "model.random_state", low=None)
    number(key(model, "log_marginal_likelihood", "model"), "model.log_marginal_likelihood", nullable=True)
    X = key(model, "X_train_coded", "model")
    if not isinstance(X, list) or len(X) < 2:
        _fail("model.X_train_coded", "must list at least 2 training runs", X)
    if len(X) > MAX_GP_POINTS:  # counted before a number is read: 40,000 runs would ask for 12 GiB
        raise SurrogateError(gp_size_error(len(X), "model.X_train_coded"))
    Xa = array(X, "model.X_train_coded", (len(X), k))
    far = np.argwhere(np.abs(Xa) > MAX_GP_CODED)
    if far.size:
        i, j = far[0]
        _fail(f"model.X_train_coded[{i}][{j}]", f"must lie within ±{MAX_GP_CODED:g} coded units (a training "
              "run is inside its factors' ranges or near them; beyond, the kernel's distances overflow)",
              float(Xa[i, j]))
    ya = array(key(model, "y_train", "model"), "model.y_train", (len(X),))
    huge = np.flatnonzero(np.abs(ya) > MAX_MAGNITUDE)
    if huge.size:
        _fail(f"model.y_train[{huge[0]}]", f"must lie within ±{MAX_MAGNITUDE:g} (the normalisation squares it)",
              float(ya[huge[0]]))
    st = obj(key(doc, "statistics", ""), "statistics")
    if "y_std" in st:
        number(st["y_std"], "statistics.y_std", positive=True)
    if "y_mean" in st:
        number(st["y_mean"], "statistics.y_mean")
    for s in ("signal_std", "loo_rmse", "loo_max_abs_error", "log_marginal_likelihood"):
        number(key(st, s, "statistics"), _join("statistics", s), nullable=True)
    number(key(st, "pred_r2", "statistics"), "statistics.pred_r2", nullable=True)
    integer(key(st, "n", "statistics"), "statistics.n")
    if "hyperparameter_runs" in st:  # the likelihood was optimised on this many of the n runs
        integer(st["hyperparameter_runs"], "statistics.hyperparameter_runs", low=2)
    for s in ("length_scale_coded", "length_scale_natural"):
        ls = obj(key(st, s, "statistics"), _join("statistics", s))
        for f in factors:
            number(key(ls, f, _join("statistics", s)), _join(_join("statistics", s), f), nullable=True)
    notes = st.get("optimizer_notes")
    if notes is not None and not (isinstance(notes, list) and all(isinstance(n, str) for n in notes)):
        _fail("statistics.optimizer_notes", "must be a list of strings", notes)


#: fields of a ``verification`` record (:func:`surrogate.verification.summarise`) the code reads
_VERIFICATION_NUMBERS = ("tolerance", "safe_margin")
_VERIFICATION_OPTIONAL = ("max_rel_error", "median_rel_error", "share_within", "share_lower_bound")
_VERIFICATION_COUNTS = ("n_fresh", "n_counted", "n_within", "n_grid")


def check_verification(v) -> dict | None:
    """The ``verification`` record of a surrogate file, checked; None when absent or null."""
    if v is None:
        return None
    path = "verification"
    obj(v, path)
    status = key(v, "status", path)
    if status not in ("verified", "unverified"):
        _fail(_join(path, "status"), "must be 'verified' or 'unverified'", status)
    for k in _VERIFICATION_NUMBERS:
        number(key(v, k, path), _join(path, k), low=0.0)
    if not float(v["tolerance"]) > 0:
        _fail(_join(path, "tolerance"), "must be > 0", v["tolerance"])
    for k in _VERIFICATION_OPTIONAL:
        if k in v:
            number(v[k], _join(path, k), nullable=True, low=0.0)
    for k in _VERIFICATION_COUNTS:
        if k in v:
            integer(v[k], _join(path, k))
    for k in ("claim", "against", "stop"):
        if k in v:
            text(v[k], _join(path, k))
    if "jumps" in v:
        _check_jumps(v["jumps"], _join(path, "jumps"))
    return dict(v)


def _check_jumps(j, path: str) -> None:
    """``verification.jumps`` (:func:`surrogate.verification.summarise_jumps`): what the statement reads."""
    obj(j, path)
    for k in ("n_found", "n_jumps", "n_points", "n_within"):
        integer(key(j, k, path), _join(path, k))
    if not j["n_within"] <= j["n_points"]:
        _fail(_join(path, "n_within"), f"must be at most n_points ({j['n_points']})", j["n_within"])
    number(key(j, "offset", path), _join(path, "offset"), low=0.0)
    if "max_rel_error" in j:
        number(j["max_rel_error"], _join(path, "max_rel_error"), nullable=True, low=0.0)
    if not isinstance(key(j, "ok", path), bool):
        _fail(_join(path, "ok"), "must be true or false", j["ok"])
    text(key(j, "claim", path), _join(path, "claim"))
