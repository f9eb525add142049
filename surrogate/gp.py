"""Kind ``"gp"``: a Gaussian-process (kriging) interpolator, scikit-learn's ``GaussianProcessRegressor``.

Kernel ``C * Matern(nu=5/2)`` with one length scale per factor (ARD), in coded
units ([-1, 1] per factor), on the normalised response (``normalize_y``); the
hyperparameters maximise the log-marginal likelihood (L-BFGS-B) from the
default start plus ``restarts`` starts drawn with a fixed ``random_state``, so a
fit is deterministic. A small ``nugget`` on the diagonal keeps the Cholesky
factor well conditioned; the GP then interpolates its training runs.

The fitted state (:class:`GPFit`) is plain numbers: the log-hyperparameters
``theta``, the coded training inputs and responses, the nugget and the
normalisation. The predictor is always rebuilt from that state (scikit-learn
refits the Cholesky factor with the optimiser off), for the fitted surrogate and
for one read back from JSON alike, so both predict bit for bit the same; no pickle.
Predictions evaluate that regressor's posterior with scikit-learn's own
arithmetic but without its per-call overhead (:class:`surrogate._gp_kernel._Posterior`).
scikit-learn is imported only when a GP is fitted or evaluated.
"""

from __future__ import annotations

import collections
import hashlib
import os
import threading
import warnings
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from surrogate import _jsonio, _schema
from surrogate._data import TrainingData
from surrogate.base import (KindSpec, Question, Surrogate, SurrogateInfo, created_stamp,
                            info_from_document, load_validation)
from surrogate.errors import SurrogateError
from surrogate.quantiles import norm_ppf
from surrogate.surface import ADEQUACY_THRESHOLDS, CODING_RULE
from surrogate._gp_kernel import _CONSTANT_BOUNDS, _LENGTH_BOUNDS, _Posterior, _SubsetStd, _kernel, _regressor
from surrogate.units import display_unit

KERNEL = "ConstantKernel * Matern(nu=2.5), one length scale per factor (ARD), coded units"
#: rows per posterior evaluation: a chunk's kernel matrix (rows x training runs) stays in the
#: cache and its memory is reused (benchmarks/README.md); a row's last bits can depend on the
#: chunk it is in, so changing it can change a limit in its last digits
_PREDICT_CHUNK = 2048
#: most numbers of a chunk's kernel matrix once ``_PREDICT_CHUNK`` rows would not fit in the cache
#: (beyond 256 training runs): a GP conditioned on many runs predicts fewer rows at a time, so its
#: kernel matrix and the triangular solve's right-hand sides stay in the cache
#: (benchmarks/README.md); a GP of at most 256 runs keeps ``_PREDICT_CHUNK``, and its last bits
_PREDICT_NUMBERS = 2 ** 18


def _chunk_rows(n_train: int) -> int:
    """Rows per posterior evaluation of a GP conditioned on ``n_train`` runs."""
    if n_train * _PREDICT_CHUNK <= 2 * _PREDICT_NUMBERS:
        return _PREDICT_CHUNK
    return max(64, _PREDICT_NUMBERS // n_train)


#: predictions kept for a repeated call (:meth:`GaussianProcessSurrogate._mean_std`), and the
#: smallest call kept
_RECENT = 4
_RECENT_MIN_ROWS = 1024
#: guards every GP's kept predictions: two scans of one GP may run side by side in threads
#: (doe.refine runs a round's nominal and conservative scans so); made anew in a forked child,
#: where a thread of the parent may have held it
_RECENT_LOCK = threading.Lock()


def _new_recent_lock() -> None:
    global _RECENT_LOCK
    _RECENT_LOCK = threading.Lock()


os.register_at_fork(after_in_child=_new_recent_lock)
# Statistics that are floats (null in the file means NaN).
_FLOAT_STATS = ("signal_std", "y_mean", "y_std", "log_marginal_likelihood", "loo_rmse",
                "loo_max_abs_error", "pred_r2")

#: Options of the GP kind: name -> (default, description).
OPTIONS = {
    "restarts": (5, "extra optimiser starts of the hyperparameters (log-uniform in their bounds)"),
    "random_state": (0, "seed of the extra starts; fixed, so a fit is deterministic"),
    "nugget": (1e-8, "variance added to the kernel's diagonal (normalised response), for conditioning"),
    "theta": (None, "log-hyperparameters to start the optimiser from (a warm start: the 'theta' of an "
                    "earlier fit's model), or to keep when optimize is false; default: the kernel's start"),
    "optimize": (True, "false: keep theta as given (no optimisation; the GP is only conditioned on the runs)"),
    "hyperparameter_runs": (None, "most training runs the hyperparameters are optimised on: with more, on "
                                  "that many space-filling runs of them, and the GP is then conditioned on "
                                  "every run; 0: on every run; default HYPERPARAMETER_RUNS"),
    "theta_runs": (None, "with optimize false: how many space-filling runs theta was optimised on, when an "
                         "earlier fit took it from a subset (recorded as stats['hyperparameter_runs'])"),
}

#: most training runs the likelihood is optimised on by default (``hyperparameter_runs``). Each
#: evaluation of the likelihood and its gradient factorises and inverts the n x n kernel, O(n^3),
#: and the optimiser's starts take a few hundred of them, while conditioning the GP on every run
#: with the hyperparameters found is one factorisation. A space-filling subset of a few hundred
#: runs determines the length scales and the signal variance of a smooth response nearly as
#: well as all of them (what refinement over a large design needs; benchmarks/README.md); below
#: this bound a fit is exactly what it always was.
HYPERPARAMETER_RUNS = 250

#: with more than this many runs in the hyperparameter subset, the optimiser's random starts run on
#: the subset's first SCOUT_RUNS (a space-filling subset of it), and only their best is optimised on the
#: whole subset: each start on the subset costs (subset / SCOUT_RUNS)^3 as much, and on a smooth
#: response the likelihood of the smaller subset has its optimum in the same basin
#: (benchmarks/README.md, "Refinement that scales")
SCOUT_RUNS = 100

#: a GP over more training runs screens a scan's conservative bound with its posterior on this
#: many space-filling runs (GaussianProcessSurrogate._screened_bound); at most this many, every
#: bound is the exact one
SCREEN_RUNS = 250

#: how far below a target (in units of the response's scale) a cheaper value must be for a
#: scan to take it for the exact one: far beyond the rounding of either (screened methods)
SCREEN_MARGIN = 1e-6


def check_options(restarts=5, random_state=0, nugget=1e-8, theta=None, optimize=True,
                  hyperparameter_runs=None, theta_runs=None) -> None:
    if not isinstance(restarts, (int, np.integer)) or isinstance(restarts, bool) or restarts < 0:
        raise SurrogateError(f"restarts must be an integer >= 0, got {restarts!r}")
    if not isinstance(random_state, (int, np.integer)) or isinstance(random_state, bool):
        raise SurrogateError(f"random_state must be an integer, got {random_state!r}")
    if not isinstance(nugget, (int, float)) or not (nugget > 0 and np.isfinite(nugget)):
        raise SurrogateError(f"nugget must be a positive number, got {nugget!r}")
    if not isinstance(optimize, (bool, np.bool_)):
        raise SurrogateError(f"optimize must be true or false, got {optimize!r}")
    if hyperparameter_runs is not None and (
            not isinstance(hyperparameter_runs, (int, np.integer)) or isinstance(hyperparameter_runs, bool)
            or hyperparameter_runs < 0 or hyperparameter_runs == 1):
        raise SurrogateError(f"hyperparameter_runs must be 0 (every run) or an integer >= 2, "
                             f"got {hyperparameter_runs!r}")
    if theta_runs is not None:
        if optimize:
            raise SurrogateError("theta_runs goes with optimize = false (it says where a kept theta came from)")
        if not isinstance(theta_runs, (int, np.integer)) or isinstance(theta_runs, bool) or theta_runs < 2:
            raise SurrogateError(f"theta_runs must be an integer >= 2, got {theta_runs!r}")
    if theta is None:
        if not optimize:
            raise SurrogateError("optimize = false needs theta (the hyperparameters to keep)")
        return
    try:
        t = np.asarray(theta, dtype=float)
    except (TypeError, ValueError):
        raise SurrogateError(f"theta must be a list of numbers, got {theta!r}") from None
    if t.ndim != 1 or not np.all(np.isfinite(t)):
        raise SurrogateError(f"theta must be a flat list of finite numbers, got {theta!r}")


def _start_theta(theta, k: int) -> np.ndarray | None:
    """``theta`` checked against ``k`` factors and clipped into the kernel's bounds."""
    if theta is None:
        return None
    t = np.asarray(theta, dtype=float)
    if t.shape != (1 + k,):
        raise SurrogateError(f"theta needs {1 + k} values (log signal variance, then one log length "
                             f"scale per factor), got {len(t)}")
    lows = np.log([_CONSTANT_BOUNDS[0]] + [_LENGTH_BOUNDS[0]] * k)
    highs = np.log([_CONSTANT_BOUNDS[1]] + [_LENGTH_BOUNDS[1]] * k)
    return np.clip(t, lows, highs)


@dataclass(frozen=True)
class GPFit:
    """The fitted state of a GP surrogate, as stored in the JSON file.

    Attributes
    ----------
    theta : ndarray, shape (1 + n_factors,)
        Log-hyperparameters as scikit-learn holds them: log signal variance (of
        the normalised response), then the log length scales (coded units).
    X : ndarray, shape (n_runs, n_factors)
        Training inputs, coded.
    y : ndarray, shape (n_runs,)
        Training responses [response unit].
    nugget : float
        Added to the kernel's diagonal (normalised scale).
    restarts, random_state : int
        How the hyperparameters were found.
    log_marginal_likelihood : float
        At ``theta``.
    stats : dict
        n, n_dropped, leave-one-out statistics (``loo_rmse``, ``loo_max_abs_error``,
        ``pred_r2``), ``y_mean`` and ``y_std`` (the normalisation), hyperparameters
        in readable units, notes of the optimiser; ``hyperparameter_runs`` when the
        likelihood was optimised on a subset of the runs (:func:`fit_gp`).
    """

    theta: np.ndarray
    X: np.ndarray
    y: np.ndarray
    nugget: float
    restarts: int
    random_state: int
    log_marginal_likelihood: float
    stats: dict = field(default_factory=dict)


def space_filling_subset(X: np.ndarray, y: np.ndarray, m: int) -> np.ndarray:
    """Indices of ``m`` of the runs ``(X, y)`` spread over the inputs: farthest-point (maximin) selection.

    The first run is the one nearest the centre of the coded box; each next one
    is the run farthest (Euclidean, coded units) from those chosen (Gonzalez's
    greedy k-centre selection, whose covering radius is at most twice the best
    possible). Ties go to the lexicographically first run (its coded inputs,
    then its response), so the chosen runs, and their order, depend only on the
    set of runs and not on the order they come in; nothing is random. All runs
    when ``m >= len(X)``.
    """
    X = np.asarray(X, dtype=float)
    n = len(X)
    if m >= n:
        return np.arange(n)
    # lexicographic order of (inputs, response): np.lexsort's last key is the first criterion
    order = np.lexsort((np.asarray(y, dtype=float),) + tuple(X[:, j] for j in range(X.shape[1] - 1, -1, -1)))
    Xs = X[order]
    pick = int(np.argmin(np.einsum("ij,ij->i", Xs, Xs)))
    chosen = [pick]
    dist = np.linalg.norm(Xs - Xs[pick], axis=1)
    for _ in range(m - 1):
        pick = int(np.argmax(dist))  # the first of equal distances: the lexicographically first run
        chosen.append(pick)
        np.minimum(dist, np.linalg.norm(Xs - Xs[pick], axis=1), out=dist)
    return order[np.asarray(chosen)]


def fit_gp(td: TrainingData, *, restarts: int = 5, random_state: int = 0, nugget: float = 1e-8,
           theta=None, optimize: bool = True, hyperparameter_runs: int | None = None,
           theta_runs: int | None = None, study_hash: str | None = None,
           question: Question | None = None) -> "GaussianProcessSurrogate":
    """Fit the GP kind (see the module docstring); ``surrogate.fit(..., kind="gp")`` calls it.

    ``theta`` starts the optimiser at an earlier fit's log-hyperparameters (a warm
    start, plus ``restarts`` random starts); with ``optimize=False`` the GP keeps
    ``theta`` and is only conditioned on the runs (one Cholesky factorisation):
    what sequential refinement uses between hyperparameter updates.

    With more training runs than ``hyperparameter_runs`` (default
    :data:`HYPERPARAMETER_RUNS`; 0: never), the likelihood is optimised on
    :func:`space_filling_subset` of that many runs (their own normalisation) and
    the GP is then conditioned on every run with the hyperparameters found:
    ``stats["hyperparameter_runs"]`` and a note say so. A kept ``theta`` that came
    from such a subset carries its count as ``theta_runs`` (what
    :meth:`GaussianProcessSurrogate.refit_options` passes on), so the record of a
    refined GP still says where its hyperparameters came from.
    """
    import sklearn
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessRegressor

    check_options(restarts, random_state, nugget, theta, optimize, hyperparameter_runs, theta_runs)
    if hyperparameter_runs is None:
        hyperparameter_runs = HYPERPARAMETER_RUNS
    k = len(td.factors)
    if len(td.y) < 2:
        raise SurrogateError(f"{len(td.y)} complete runs cannot fit a Gaussian process; need at least 2")
    if len(td.y) > _schema.MAX_GP_POINTS:
        raise SurrogateError(_schema.gp_size_error(len(td.y), "the table"))
    X, y = np.ascontiguousarray(td.coded, dtype=float), np.asarray(td.y, dtype=float)
    # what a saved GP must hold to load again (surrogate._schema.check_gp): refused here, not after the
    # fit (the table's reader already holds responses to ±MAX_MAGNITUDE)
    far = np.argwhere(np.abs(X) > _schema.MAX_GP_CODED)
    if far.size:
        i, j = far[0]
        raise SurrogateError(f"run {td.index[i]!r}: {td.factors[j]} is {X[i, j]:.4g} coded units from its range's "
                             f"centre; a Gaussian process takes runs within ±{_schema.MAX_GP_CODED:g} (check the "
                             "coding against the table)")
    start = _start_theta(theta, k)
    kernel = _kernel(k) if start is None else _kernel(k).clone_with_theta(start)
    notes = []
    subset = (space_filling_subset(X, y, int(hyperparameter_runs))
              if optimize and hyperparameter_runs and len(y) > hyperparameter_runs else None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ConvergenceWarning)
        if optimize:
            on = slice(None) if subset is None else subset
            starts = int(restarts)
            if subset is not None and starts > 0 and len(subset) > SCOUT_RUNS:
                # the starts on the subset's first SCOUT_RUNS (space-filling themselves), then one
                # optimisation on the whole subset from their best
                scout = GaussianProcessRegressor(kernel=kernel, alpha=float(nugget), normalize_y=True,
                                                 n_restarts_optimizer=starts,
                                                 random_state=int(random_state)).fit(X[subset[:SCOUT_RUNS]],
                                                                                     y[subset[:SCOUT_RUNS]])
                kernel, starts = kernel.clone_with_theta(np.asarray(scout.kernel_.theta, dtype=float)), 0
                notes.append(f"optimiser starts on {SCOUT_RUNS} space-filling runs, the best of them "
                             f"optimised on {len(subset):,}")
            gpr = GaussianProcessRegressor(kernel=kernel, alpha=float(nugget), normalize_y=True,
                                           n_restarts_optimizer=starts,
                                           random_state=int(random_state)).fit(X[on], y[on])
            if subset is not None:
                # every run conditions the GP, on the subset's hyperparameters: one factorisation
                gpr = _regressor(np.asarray(gpr.kernel_.theta, dtype=float), X, y, float(nugget))
                notes.append(f"hyperparameters optimised on {len(subset):,} space-filling runs of "
                             f"{len(y):,} (hyperparameter_runs), then conditioned on every run")
        else:
            gpr = _regressor(start, X, y, float(nugget))
            restarts = 0
            notes.append("hyperparameters kept as given (not optimised on these runs)" if theta_runs is None else
                         f"hyperparameters kept as given (optimised on {int(theta_runs):,} space-filling runs "
                         "of an earlier fit, not on these runs)")
    for w in caught:
        if issubclass(w.category, ConvergenceWarning):
            notes.append(str(w.message).split("\n")[0])
    theta = np.asarray(gpr.kernel_.theta, dtype=float)
    # the state, not the optimiser's object, defines the surrogate (identical after reload)
    model = GPFit(theta=theta, X=X, y=y, nugget=float(nugget), restarts=int(restarts),
                  random_state=int(random_state),
                  log_marginal_likelihood=float(gpr.log_marginal_likelihood_value_))
    info = td.info(created=created_stamp(**{"scikit-learn": sklearn.__version__}),
                   study_hash=study_hash, question=question)
    rs = GaussianProcessSurrogate(info, model)
    model.stats.update(rs._statistics(td.n_dropped, notes))
    # only then: a fit whose hyperparameters saw every run keeps its statistics as they were
    if subset is not None or theta_runs is not None:
        model.stats["hyperparameter_runs"] = int(len(subset) if subset is not None else theta_runs)
    return rs


class GaussianProcessSurrogate(Surrogate):
    """A Gaussian-process (kriging) surrogate (kind ``"gp"``).

    Built by ``surrogate.fit(..., kind="gp")`` or :func:`surrogate.load`.
    Inversion (``limit``, ``window``, ``optimum``) uses the vectorised scan and
    bisection of :mod:`surrogate.inversion`; ``confidence=`` bounds use the
    posterior standard deviation (normal quantiles).

    Attributes
    ----------
    model : GPFit
    stats : dict
        As :attr:`GPFit.stats`.
    """

    kind: ClassVar[str] = "gp"
    supports: ClassVar[dict[str, bool]] = {"std": True, "interval": True, "closed_form": False}
    html_statistics: ClassVar[tuple] = (
        ("loo_rmse", "leave-one-out RMSE", "response"),
        ("loo_max_abs_error", "leave-one-out largest error", "response"),
        ("pred_r2", "leave-one-out predicted R²", ""), ("signal_std", "signal standard deviation", "response"),
        ("log_marginal_likelihood", "log-marginal likelihood", ""))

    def __init__(self, info: SurrogateInfo, model: GPFit, *, validation: dict | None = None,
                 limit_check: list | None = None):
        super().__init__(info, validation=validation, limit_check=limit_check)
        if model.X.ndim != 2 or model.X.shape[1] != len(self.factors) or model.y.shape != (len(model.X),):
            raise SurrogateError("GP training inputs and responses do not match the factors")
        if model.theta.shape != (1 + len(self.factors),):
            raise SurrogateError("GP hyperparameters do not match the factors")
        self.model = model
        self.stats = model.stats
        self._gpr = None
        self._posterior = None
        self._subset_std: _SubsetStd | None = None  # built on a scan's first screened bound
        self._ceiling: float | None = None  # the mean's largest possible value (_mean_ceiling)
        # the last few predictions, keyed by their inputs' bytes (see _mean_std)
        self._recent: collections.OrderedDict = collections.OrderedDict()

    def __repr__(self) -> str:
        return (f"GaussianProcessSurrogate(response={self.response!r}, factors={self.factors!r}, "
                f"runs={len(self.model.y)})")

    @property
    def regressor(self):
        """The scikit-learn predictor rebuilt from :attr:`model` (built once, on first use)."""
        if self._gpr is None:
            m = self.model
            self._gpr = _regressor(m.theta, m.X, m.y, m.nugget)
        return self._gpr

    @property
    def posterior(self) -> _Posterior:
        """The regressor's posterior mean and standard deviation (:class:`surrogate._gp_kernel._Posterior`)."""
        if self._posterior is None:
            self._posterior = _Posterior(self.regressor)
        return self._posterior

    def refit_options(self, optimize: bool = True) -> dict:
        """``theta`` of this fit as a warm start (``optimize``, no random restarts) or kept as is."""
        m = self.model
        opts = {"theta": m.theta.tolist(), "nugget": m.nugget, "random_state": m.random_state}
        if optimize:
            return {**opts, "restarts": 0}
        sub = self.stats.get("hyperparameter_runs")
        return {**opts, "optimize": False, **({"theta_runs": int(sub)} if sub else {})}

    @property
    def length_scales(self) -> dict[str, float]:
        """Length scale of each factor in its natural units (ARD: small = the response varies fast)."""
        ell = np.exp(self.model.theta[1:])
        return {f: float(l * 0.5 * (self._high[i] - self._low[i])) for i, (f, l) in
                enumerate(zip(self.factors, ell))}

    # ------------------------------------------------------------- hooks
    def _mean_std(self, coded, want_std: bool):
        """Posterior mean (and standard deviation) at ``coded``, in the response's units.

        A conservative limit's scan and the nominal limit's scan at the same points
        ask for the same predictions (the bound needs the mean and the standard
        deviation, the nominal limit the mean): the last :data:`_RECENT` results
        are kept, keyed by the inputs' bytes, and handed out as copies. The mean
        is the same number either way (scikit-learn computes it before, and
        independently of, the standard deviation).
        """
        arrays = np.broadcast_arrays(*coded)
        shape = arrays[0].shape
        X = np.stack([a.ravel() for a in arrays], axis=1) if arrays else np.empty((1, 0))
        key = (X.shape, hashlib.blake2b(np.ascontiguousarray(X).tobytes(), digest_size=16).digest())
        with _RECENT_LOCK:
            kept = self._recent.get(key)
            if kept is not None and (kept[1] is not None or not want_std):
                self._recent.move_to_end(key)
            else:
                kept = None
        if kept is not None:
            mean, std = kept
            return mean.reshape(shape).copy(), (std.reshape(shape).copy() if want_std else None)
        mean = np.empty(len(X))
        std = np.empty(len(X)) if want_std else None
        post = self.posterior
        step = _chunk_rows(len(self.model.y))
        for s in range(0, len(X), step):
            sl = slice(s, s + step)
            if want_std:
                mean[sl], std[sl] = post(X[sl], True)
            else:
                mean[sl] = post(X[sl], False)[0]
        if len(X) >= _RECENT_MIN_ROWS:  # a scan's worth: small calls are cheaper than their key
            with _RECENT_LOCK:
                self._recent[key] = (mean.copy(), None if std is None else std.copy())
                while len(self._recent) > _RECENT:
                    self._recent.popitem(last=False)
        return mean.reshape(shape), (std.reshape(shape) if want_std else None)

    def _predict(self, coded):
        return self._mean_std(coded, False)[0]

    def _predict_std(self, coded):
        return self._mean_std(coded, True)[1]

    #: most training runs whose Cholesky factor the report's page carries (n² numbers)
    EVALUABLE_ROWS: ClassVar[int] = 400

    def evaluable(self, levels, component_level=None) -> dict | None:
        """The posterior's pieces: scaled training inputs, alpha, the Cholesky factor, the normalisation."""
        post = self.posterior
        if len(post.train) > self.EVALUABLE_ROWS:
            return None
        at = (lambda lv: lv) if component_level is None else component_level
        return {
            "type": "gp",
            "length_scale": np.atleast_1d(post.length_scale).astype(float).tolist(),
            "train": np.asarray(post.train, float).tolist(),
            "alpha": np.asarray(post.alpha, float).ravel().tolist(),
            "L": np.asarray(post.L, float).tolist(),
            "constant": float(post.constant),
            "y_mean": float(np.ravel(post.y_mean)[0]),
            "y_std": float(np.ravel(post.y_std)[0]),
            "noise": float(self._noise_variance()),
            "q2": {f"{lv:g}": float(norm_ppf(0.5 + 0.5 * at(lv))) for lv in levels},
            "q1": {f"{lv:g}": float(norm_ppf(at(lv))) for lv in levels},
        }

    def _noise_variance(self) -> float:
        # the nugget is on the normalised scale; the regressor's own normalisation carries it back
        # (a file's statistics may leave y_std out, and are not what the posterior uses)
        return self.model.nugget * float(np.ravel(self.posterior.y_std)[0]) ** 2

    def _interval(self, coded, kind, level):
        mean, std = self._mean_std(coded, True)
        var = std ** 2 + (self._noise_variance() if kind == "prediction" else 0.0)
        half = norm_ppf(0.5 + 0.5 * level) * np.sqrt(var)
        return mean - half, mean + half

    def _bound(self, coded, level):
        # the upper one-sided prediction bound of a new run, as for the quadratic
        mean, std = self._mean_std(coded, True)
        return mean + norm_ppf(level) * np.sqrt(std ** 2 + self._noise_variance())

    def _mean_ceiling(self) -> float:
        """A value the posterior mean exceeds nowhere, at any input [response units].

        The mean is ``y_mean + y_std k(x)ᵀα`` with ``k(x)ᵀα = <f, k(x, ·)>`` in the kernel's
        reproducing-kernel Hilbert space, ``f = Σ α_i k(x_i, ·)``; by Cauchy–Schwarz
        ``|k(x)ᵀα| <= ||f|| sqrt(k(x, x)) = sqrt(αᵀKα) sqrt(c)`` (``K`` the kernel matrix of the
        training inputs without the nugget, ``c`` the signal variance). A response far below
        the target everywhere is so told without evaluating it.
        """
        if self._ceiling is None:
            post = self.posterior
            a = np.asarray(post.alpha, dtype=float).ravel()
            K = post.kernel(np.asarray(self.regressor.X_train_, dtype=float))
            norm2 = max(float(a @ K @ a), 0.0)
            self._ceiling = (float(np.ravel(post.y_mean)[0])
                             + float(np.ravel(post.y_std)[0]) * float(np.sqrt(post.constant * norm2)))
        return self._ceiling

    def _bound_ceiling(self, level: float) -> float:
        """A value :meth:`_bound` at ``level`` (at least 0.5) exceeds nowhere: the mean's ceiling
        plus the bound's widening at the prior's standard deviation (the posterior's is never larger)."""
        y_std = float(np.ravel(self.posterior.y_std)[0])
        return self._mean_ceiling() + norm_ppf(level) * float(
            np.sqrt(self.posterior.constant * y_std ** 2 + self._noise_variance()))

    def _below(self, value, t) -> np.ndarray:
        """Where ``value`` is below the targets ``t`` by :data:`SCREEN_MARGIN` of the response's scale."""
        scale = float(np.ravel(self.posterior.y_std)[0])
        return np.asarray(value, dtype=float) <= np.asarray(t, dtype=float) - SCREEN_MARGIN * scale

    def _screened_predict(self, coded, t):
        """:meth:`_predict` where it may exceed ``t``; elsewhere the mean's ceiling (below ``t``)."""
        arrays = np.broadcast_arrays(*coded, np.asarray(t, dtype=float))
        out = np.full(arrays[0].shape, self._mean_ceiling())
        open_ = ~self._below(out, arrays[-1])
        if open_.any():
            out[open_] = self._predict([a[open_] for a in arrays[:-1]])
        return out

    def _screened_bound(self, coded, level, t):
        """:meth:`_bound` where it may exceed ``t``; elsewhere an upper bound of it that does not.

        Each row takes the first of these that is below ``t`` by :data:`SCREEN_MARGIN` of
        the response's scale (far beyond rounding), or else the exact bound: the bound's
        ceiling (:meth:`_bound_ceiling`); over :data:`SCREEN_RUNS` training runs, the
        bound widened to the standard deviation of the posterior on a space-filling subset
        of them (:class:`surrogate._gp_kernel._SubsetStd`, never smaller, a fraction of the
        O(n²) cost per input). The exact bound is below each of them, so the value minus
        ``t`` has the exact bound's sign everywhere: what a scan reads.
        """
        if float(level) < 0.5:
            return self._bound(coded, level)
        arrays = np.broadcast_arrays(*coded, np.asarray(t, dtype=float))
        cols, tt = arrays[:-1], arrays[-1]
        out = np.full(tt.shape, self._bound_ceiling(level))
        open_ = ~self._below(out, tt)
        if open_.any() and len(self.model.y) > SCREEN_RUNS:
            if self._subset_std is None:
                rows = space_filling_subset(self.model.X, self.model.y, SCREEN_RUNS)
                self._subset_std = _SubsetStd(self.posterior, rows, self.model.nugget)
            at = [c[open_] for c in cols]
            sd = self._subset_std(np.stack(at, axis=-1))
            out[open_] = self._predict(at) + norm_ppf(level) * np.sqrt(sd ** 2 + self._noise_variance())
            open_ &= ~self._below(out, tt)
        if open_.any():
            out[open_] = self._bound([c[open_] for c in cols], level)
        return out

    def _statistics(self, n_dropped: int, notes: list) -> dict:
        """Leave-one-out residuals in closed form (Rasmussen & Williams, eq. 5.12), normalisation."""
        from scipy.linalg import cho_solve

        gpr = self.regressor
        y = self.model.y
        y_std = float(np.atleast_1d(gpr._y_train_std)[0])
        kinv = cho_solve((gpr.L_, True), np.eye(len(y)))
        loo = np.asarray(gpr.alpha_).ravel() / np.diag(kinv) * y_std  # y_i - mean_{-i}(x_i)
        sst = float(np.sum((y - y.mean()) ** 2))
        press = float(np.sum(loo ** 2))
        return {
            "n": int(len(y)),
            "n_dropped": int(n_dropped),
            "kernel": KERNEL,
            "signal_std": float(np.sqrt(np.exp(self.model.theta[0])) * y_std),
            "length_scale_coded": {f: float(v) for f, v in zip(self.factors, np.exp(self.model.theta[1:]))},
            "length_scale_natural": self.length_scales,
            "y_mean": float(np.atleast_1d(gpr._y_train_mean)[0]),
            "y_std": y_std,
            "log_marginal_likelihood": self.model.log_marginal_likelihood,
            "loo_rmse": float(np.sqrt(press / len(y))),
            "loo_max_abs_error": float(np.max(np.abs(loo))),
            "pred_r2": 1.0 - press / sst if sst > 0 else float("nan"),
            "optimizer_notes": list(notes),
        }

    # -------------------------------------------------------------- verdict
    @property
    def fit_adequacy(self) -> str:
        """Plain-language verdict: leave-one-out predicted R² and, once set, the validation."""
        th = ADEQUACY_THRESHOLDS
        pr2 = self.stats.get("pred_r2")
        problems = []
        if pr2 is None or not np.isfinite(pr2):
            problems.append("leave-one-out predicted R² is not available")
        elif pr2 < th["pred_r2_min"]:
            problems.append(f"leave-one-out predicted R² = {pr2:.3f} < {th['pred_r2_min']:.2f}")
        problems += self._validation_problems(th)
        v = self.validation
        if problems:
            return "NOT adequate: " + "; ".join(problems)
        if not v:
            return (f"adequate on leave-one-out (predicted R² = {pr2:.3f}); "
                    "not yet checked on held-out runs")
        return (f"adequate: validation RMSE {v['rmse_pct_of_range']:.1f}% and largest error "
                f"{v['max_abs_error_pct_of_range']:.1f}% of the response range on {v['n']} held-out runs; "
                f"leave-one-out predicted R² = {pr2:.3f}")

    # ---------------------------------------------------------- text and file
    def _summary(self) -> str:
        s = self.stats
        u = f" [{display_unit(self.response_unit)}]" if self.response_unit else ""
        out = [f"Gaussian-process surrogate for {self.response}{u} in {', '.join(self.factors)}",
               f"Kernel: {KERNEL}; scikit-learn GaussianProcessRegressor, normalize_y, nugget "
               f"{self.model.nugget:g}, {self.model.restarts} optimiser restarts (random_state "
               f"{self.model.random_state})",
               f"Runs used: {s.get('n')}" + (f" ({s['n_dropped']} dropped)" if s.get("n_dropped") else "")
               + (f"; hyperparameters optimised on {s['hyperparameter_runs']} space-filling runs of them"
                  if s.get("hyperparameter_runs") else ""),
               "Coding: coded = (natural - centre) / half-range"]
        for f in self.factors:
            lo, hi = self.coding[f]
            unit = f" [{display_unit(self.units[f])}]" if self.units[f] else ""
            out.append(f"  {f}{unit}: {lo:g} .. {hi:g}; length scale {s['length_scale_natural'][f]:.4g}"
                       f" ({s['length_scale_coded'][f]:.4g} coded)")
        out.append(f"Signal standard deviation: {s['signal_std']:.4g}{u}; log-marginal likelihood "
                   f"{s['log_marginal_likelihood']:.4f}")
        out.append(f"Leave-one-out: RMSE {s['loo_rmse']:.4g}{u}, largest error {s['loo_max_abs_error']:.4g}{u}, "
                   f"predicted R² {s['pred_r2']:.4f}")
        for n in s.get("optimizer_notes") or []:
            out.append(f"Optimiser note: {n}")
        out += self._validation_lines(u)
        out.append(f"Verdict: {self.adequacy}")
        if self.adequacy != self.fit_adequacy:
            out.append(f"Fit diagnostics: {self.fit_adequacy}")
        return "\n".join(out) + "\n"

    def _document(self) -> dict:
        import sklearn  # noqa: F401 - the version is part of the record

        m = self.model
        doc = self._plain_doc(CODING_RULE)
        doc.update({
            "model": {
                "kernel": KERNEL,
                "theta": m.theta.tolist(),
                "nugget": m.nugget,
                "normalize_y": True,
                "restarts": m.restarts,
                "random_state": m.random_state,
                "log_marginal_likelihood": m.log_marginal_likelihood,
                "X_train_coded": m.X.tolist(),
                "y_train": m.y.tolist(),
            },
            "statistics": m.stats,
        })
        doc.update(self._trailer())
        return doc

    @classmethod
    def _from_document(cls, doc: dict) -> "GaussianProcessSurrogate":
        _schema.check_gp(doc, constant_bounds=_CONSTANT_BOUNDS, length_bounds=_LENGTH_BOUNDS)
        info = info_from_document(doc)
        model = doc["model"]
        k = len(info.factors)
        X = np.asarray(model["X_train_coded"], dtype=float).reshape(-1, k)
        y = np.asarray(model["y_train"], dtype=float)
        stats_ = {k: (_jsonio.nan(v) if k in _FLOAT_STATS else v)
                  for k, v in (doc.get("statistics") or {}).items()}
        for key in ("length_scale_coded", "length_scale_natural"):
            stats_[key] = {f: _jsonio.nan(v) for f, v in stats_[key].items()}
        fit = GPFit(theta=np.asarray(model["theta"], dtype=float), X=X, y=y,
                    nugget=float(model["nugget"]), restarts=int(model["restarts"]),
                    random_state=int(model["random_state"]),
                    log_marginal_likelihood=float(_jsonio.nan(model["log_marginal_likelihood"])),
                    stats=stats_)
        return cls(info, fit, validation=load_validation(doc), limit_check=doc.get("limit_check"))


#: The registry entry of this kind (see :data:`surrogate.kinds.KINDS`).
KIND = KindSpec(GaussianProcessSurrogate, fit_gp, OPTIONS, check_options)

__all__ = ["GaussianProcessSurrogate", "GPFit", "fit_gp", "space_filling_subset", "KIND", "OPTIONS", "KERNEL",
           "HYPERPARAMETER_RUNS"]
