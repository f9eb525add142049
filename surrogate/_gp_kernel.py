"""The GP kind's kernel, the scikit-learn regressor of a fitted state, and its posterior evaluated by hand.

The kind fits with scikit-learn (:func:`surrogate.gp.fit_gp`) and predicts with
:class:`_Posterior`: scikit-learn's own arithmetic without its per-call overhead,
bit for bit its numbers.
"""

from __future__ import annotations

import math

import numpy as np

from surrogate.errors import SurrogateError

# Hyperparameter bounds in coded units: length scales from 1/200 to 50 times the
# half-range, signal variance of the normalised response from 1e-3 to 1e3.
_LENGTH_BOUNDS = (1e-2, 1e2)
_CONSTANT_BOUNDS = (1e-3, 1e3)


def _kernel(n_factors: int):
    """The kernel of :data:`surrogate.gp.KERNEL`, at its starting hyperparameters, with their bounds."""
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern

    return ConstantKernel(1.0, _CONSTANT_BOUNDS) * Matern(
        length_scale=np.ones(n_factors), length_scale_bounds=_LENGTH_BOUNDS, nu=2.5)


def _regressor(theta: np.ndarray, X: np.ndarray, y: np.ndarray, nugget: float):
    """The predictor of a fitted state: fixed hyperparameters, optimiser off."""
    from sklearn.gaussian_process import GaussianProcessRegressor

    kernel = _kernel(X.shape[1]).clone_with_theta(np.asarray(theta, dtype=float))
    return GaussianProcessRegressor(kernel=kernel, alpha=nugget, normalize_y=True,
                                    optimizer=None).fit(X, y)


def _matern52(a: np.ndarray, b: np.ndarray, constant: float) -> np.ndarray:
    """``constant * Matérn 5/2`` between length-scaled rows ``a`` and ``b``, evaluated in place
    in scikit-learn's order of operations (so :class:`_Posterior` is its predict bit for bit)."""
    from scipy.spatial.distance import cdist

    K = cdist(a, b, metric="euclidean")
    K *= _Posterior._SQRT5
    e = np.negative(K)
    np.exp(e, out=e)
    q = np.square(K)
    q /= 3.0
    K += 1.0
    K += q
    K *= e
    K *= constant
    return K


class _Posterior:
    """The posterior mean and standard deviation of a fitted ``GaussianProcessRegressor``.

    The same arithmetic as ``GaussianProcessRegressor.predict`` (scikit-learn
    1.x: the Matérn 5/2 kernel on ``cdist`` of the length-scaled inputs, times
    the constant, ``K @ alpha_``, ``solve_triangular(L_, K.T)``, the normalisation
    undone), in the same order, so the numbers are bit for bit scikit-learn's
    for the same rows (``tests/surrogate/test_gp_closed_form.py`` compares them on every call
    shape). What it leaves out is the per-call input validation and kernel
    dispatch, which cost more than the arithmetic for the small calls a root
    finder makes (benchmarks/README.md), and its temporaries: the kernel is
    evaluated in place.
    """

    _SQRT5 = math.sqrt(5)

    def __init__(self, gpr):
        k1, k2 = gpr.kernel_.k1, gpr.kernel_.k2  # ConstantKernel * Matern(nu=2.5), as _kernel builds
        if getattr(k2, "nu", None) != 2.5 or not hasattr(k1, "constant_value"):
            raise SurrogateError(f"unexpected GP kernel {gpr.kernel_!r}")
        self.length_scale = np.squeeze(np.asarray(k2.length_scale, dtype=float)).astype(float)
        self.train = gpr.X_train_ / self.length_scale
        self.constant = k1.constant_value
        self.alpha = gpr.alpha_
        self.L = gpr.L_
        self.y_mean = gpr._y_train_mean
        self.y_std = gpr._y_train_std

    def kernel(self, X: np.ndarray) -> np.ndarray:
        return _matern52(X / self.length_scale, self.train, self.constant)

    def __call__(self, X: np.ndarray, want_std: bool):
        K = self.kernel(np.asarray(X, dtype=float))
        mean = K @ self.alpha
        mean = self.y_std * mean + self.y_mean
        if not want_std:
            return mean, None
        from scipy.linalg import solve_triangular

        V = solve_triangular(self.L, K.T, lower=True, check_finite=False)
        var = np.full(len(X), self.constant)
        var -= np.einsum("ij,ji->i", V.T, V)
        var[var < 0] = 0.0  # rounding (scikit-learn warns and does the same)
        var = np.outer(var, self.y_std ** 2).reshape(-1)
        return mean, np.sqrt(var)


class _SubsetStd:
    """The posterior standard deviation given only some of the training runs: an upper bound of the full one.

    Conditioning a Gaussian process on more observations never increases its
    posterior variance, so the standard deviation of the same GP (the same
    kernel, nugget and normalisation) given the runs ``rows`` alone is at least
    the one given every run, at every input. It costs ``len(rows)²`` per input
    instead of ``n²``: what a scan that reads only the sign of a bound minus a
    target needs where the cheap bound already settles it
    (:meth:`surrogate.gp.GaussianProcessSurrogate._screened_bound`).
    """

    def __init__(self, post: _Posterior, rows: np.ndarray, nugget: float):
        from scipy.linalg import cholesky

        self.post = post
        self.train = post.train[np.asarray(rows)]
        K = _matern52(self.train, self.train, post.constant)
        K[np.diag_indices_from(K)] += float(nugget)
        self.L = cholesky(K, lower=True, check_finite=False)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Standard deviation [response units] at coded rows ``X`` given the subset."""
        from scipy.linalg import solve_triangular

        X = np.asarray(X, dtype=float)
        K = _matern52(X / self.post.length_scale, self.train, self.post.constant)
        V = solve_triangular(self.L, K.T, lower=True, check_finite=False)
        var = self.post.constant - np.einsum("ij,ij->j", V, V)
        var[var < 0] = 0.0
        return np.sqrt(var) * float(np.ravel(self.post.y_std)[0])
