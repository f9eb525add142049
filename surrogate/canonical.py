"""Canonical analysis with rsm's ridge threshold, canonical paths, steepest ascent and ridge analysis.

All of it works on the fitted polynomial in coded units, ``eta = b0 + x'b + x'Bx``
(``B`` symmetric, the interactions split in halves), as R's rsm does:

- :func:`canonical` - the eigen-analysis of ``B`` and the stationary point
  ``x_s = -1/2 U diag(1/lambda) U' b`` over the *active* eigenvalues, those with
  ``|lambda| >= threshold``. rsm's default threshold is ``0.1 max|lambda|``: an
  eigenvalue smaller than a tenth of the largest is treated as zero (a ridge), and
  the stationary point moves to the point of the ridge nearest the design centre.
  ``threshold=0`` gives the exact stationary point (``summary(rsm)`` uses 1e-4).
  Inactive eigenvalues are reported as 0, as rsm does.
- :func:`canonical_path` - rsm's ``canonical.path``: ``x_s + d v`` along an eigenvector.
- :func:`steepest` - rsm's ``steepest``: for a first-order model the line along
  ``b / |b|`` (``-b`` for descent); with curvature, the ridge-analysis path
  (:func:`ridge`), which is what rsm computes for second-order models.
- :func:`ridge` - Hoerl's ridge analysis: at each radius ``R`` the point of the
  sphere ``|x| = R`` with the highest (lowest) prediction, from
  ``(B - gamma I) x = -b / 2`` with ``gamma`` above the largest (below the smallest)
  eigenvalue, solved for ``|x| = R`` by ``scipy.optimize.brentq``.

Paths are DataFrames with the distance, the coded and natural factor values and the
predicted response (``yhat``, on the response scale).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from surrogate._polynomial import to_natural
from surrogate.errors import SurrogateError

#: rsm's default ridge threshold, as a fraction of the largest |eigenvalue|.
DEFAULT_THRESHOLD_FRACTION = 0.1


def linear_and_quadratic(exponents, params, k: int):
    """``b`` (k,) and symmetric ``B`` (k, k) of the polynomial in coded units."""
    b = np.zeros(k)
    B = np.zeros((k, k))
    for coef, row in zip(params, np.asarray(exponents)):
        nz = np.flatnonzero(row)
        if row.sum() == 1:
            b[nz[0]] = coef
        elif row.sum() == 2 and len(nz) == 1:
            B[nz[0], nz[0]] = coef
        elif row.sum() == 2:
            B[nz[0], nz[1]] = B[nz[1], nz[0]] = coef / 2.0
    return b, B


def _eigen(B):
    evals, evecs = np.linalg.eigh(B)
    order = np.argsort(evals)[::-1]
    return evals[order], evecs[:, order]


@dataclass(frozen=True)
class CanonicalResult:
    """What :func:`canonical` finds.

    Attributes
    ----------
    stationary : Series
        The (threshold-moved) stationary point in natural units, by factor;
        ``stationary_coded`` the same in coded units.
    eigenvalues : ndarray
        Descending; those below ``threshold`` in absolute value set to 0 (rsm).
    eigenvectors : DataFrame
        Rows = factors, column ``i`` pairs with ``eigenvalues[i]``.
    kind : str
        "maximum", "minimum", "saddle", or "ridge" when an eigenvalue is inactive
        (a "stationary ridge" when the dropped directions carry no slope, a "rising
        ridge" otherwise), "plane" for a first-order model.
    threshold : float
    predicted : float
        The prediction at the point [response unit].
    inside : bool
        The point lies in the coded cube [-1, 1]^k.
    """

    stationary: pd.Series
    stationary_coded: pd.Series
    eigenvalues: np.ndarray
    eigenvectors: pd.DataFrame
    kind: str
    threshold: float
    predicted: float
    inside: bool


def canonical(rs, threshold: float | None = None) -> CanonicalResult:
    """Canonical analysis of ``rs`` with rsm's threshold rule (see the module docstring)."""
    k = len(rs.factors)
    b, B = linear_and_quadratic(rs.exponents, rs.params, k)
    evals, evecs = _eigen(B)
    biggest = float(np.max(np.abs(evals))) if k else 0.0
    if threshold is None:
        threshold = DEFAULT_THRESHOLD_FRACTION * biggest
    threshold = float(threshold)
    if not threshold >= 0:
        raise SurrogateError(f"threshold must be >= 0, got {threshold!r}")
    if biggest == 0.0:
        kind = "plane"
        active = np.zeros(k, dtype=bool)
    else:
        if threshold > biggest:
            raise SurrogateError(f"threshold {threshold:g} is greater than the largest |eigenvalue| "
                                 f"{biggest:g}")
        active = np.abs(evals) >= threshold if threshold > 0 else evals != 0.0
    U, lam = evecs[:, active], evals[active]
    xs = -0.5 * U @ ((U.T @ b) / lam) if active.any() else np.zeros(k)
    shown = np.where(active, evals, 0.0)
    if biggest != 0.0:
        if active.all():
            kind = "maximum" if np.all(lam < 0) else "minimum" if np.all(lam > 0) else "saddle"
        else:
            slope = evecs[:, ~active].T @ (b + 2.0 * B @ xs)
            rising = np.any(np.abs(slope) > 1e-8 * max(1.0, float(np.max(np.abs(b)))))
            kind = "rising ridge" if rising else "stationary ridge"
    low, high = rs._low, rs._high
    zs = to_natural(xs, low, high)
    predicted = float(rs.predict(**dict(zip(rs.factors, zs))))
    return CanonicalResult(
        stationary=pd.Series(zs, index=pd.Index(rs.factors, name="factor")),
        stationary_coded=pd.Series(xs, index=pd.Index(rs.factors, name="factor")),
        eigenvalues=shown,
        eigenvectors=pd.DataFrame(evecs, index=pd.Index(rs.factors, name="factor"),
                                  columns=[f"v{i + 1}" for i in range(k)]),
        kind=kind, threshold=threshold, predicted=predicted,
        inside=bool(np.all(np.abs(xs) <= 1.0)),
    )


def _path_frame(rs, dist, X) -> pd.DataFrame:
    X = np.atleast_2d(np.asarray(X, dtype=float))
    Z = to_natural(X, rs._low, rs._high)
    out = pd.DataFrame({"dist": np.asarray(dist, dtype=float)})
    for i, f in enumerate(rs.factors):
        out[f"{f}_coded"] = X[:, i]
    for i, f in enumerate(rs.factors):
        out[f] = Z[:, i]
    out["yhat"] = np.asarray(rs.predict(**{f: Z[:, i] for i, f in enumerate(rs.factors)}), dtype=float)
    return out


def _dist(dist, name="dist"):
    d = np.atleast_1d(np.asarray(dist, dtype=float))
    if d.ndim != 1 or not np.all(np.isfinite(d)):
        raise SurrogateError(f"{name} must be a list of finite distances (coded units), got {dist!r}")
    return d


def canonical_path(rs, dist=None, which: int | None = None, descent: bool = False,
                   threshold: float | None = None) -> pd.DataFrame:
    """rsm's ``canonical.path``: ``x_s + d v_which`` for each ``d`` in ``dist`` (coded units).

    ``which`` (1-based, as in rsm) picks the eigenvector: default the first (the
    largest eigenvalue: the slowest fall, or a rise) for ascent, the last for
    ``descent=True``. ``dist`` defaults to rsm's -5, -4.5, ..., 5.
    """
    d = _dist(np.arange(-5.0, 5.01, 0.5) if dist is None else dist)
    can = canonical(rs, threshold)
    k = len(rs.factors)
    which = (k if descent else 1) if which is None else int(which)
    if not 1 <= which <= k:
        raise SurrogateError(f"which must be 1..{k}, got {which}")
    v = can.eigenvectors.to_numpy()[:, which - 1]
    X = can.stationary_coded.to_numpy()[None, :] + d[:, None] * v[None, :]
    return _path_frame(rs, d, X)


def ridge(rs, radii=None, ascent: bool = True) -> pd.DataFrame:
    """Ridge analysis: the highest (``ascent=False``: lowest) prediction on each sphere ``|x| = R``.

    ``radii`` in coded units (default 0, 0.5, ..., 5 as rsm's ``steepest``).
    """
    r = np.abs(_dist(np.arange(0.0, 5.01, 0.5) if radii is None else radii, "radii"))
    k = len(rs.factors)
    b, B = linear_and_quadratic(rs.exponents, rs.params, k)
    sign = 1.0 if ascent else -1.0
    b, B = sign * b, sign * B  # a minimum of eta is a maximum of -eta
    evals, evecs = _eigen(B)
    bt = evecs.T @ b
    X = np.zeros((len(r), k))
    for n, R in enumerate(r):
        if R == 0.0:
            continue
        if not np.any(B):
            X[n] = R * b / np.linalg.norm(b) if np.any(b) else 0.0
            continue
        lam1 = evals[0]

        def radius(gamma):
            return np.sqrt(np.sum((0.5 * bt / (gamma - evals)) ** 2)) - R

        if abs(bt[0]) < 1e-12 * max(1.0, np.linalg.norm(bt)):
            raise SurrogateError("ridge analysis: the slope has no component along the leading "
                                 "eigenvector (the degenerate 'hard case'); no unique ridge")
        lo = lam1 + 1e-12 * max(1.0, abs(lam1))
        hi = lam1 + 1.0
        while radius(hi) > 0:
            hi = lam1 + 2.0 * (hi - lam1)
        while radius(lo) < 0:
            lo = lam1 + 0.5 * (lo - lam1)
        from scipy import optimize

        gamma = optimize.brentq(radius, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=500)
        X[n] = evecs @ (0.5 * bt / (gamma - evals))
    return _path_frame(rs, r, X)


def steepest(rs, dist=None, ascent: bool = True) -> pd.DataFrame:
    """rsm's ``steepest``: the path of steepest ascent (``ascent=False``: descent) from the centre.

    A first-order model gives the straight line ``d b / |b|``; with curvature the
    path is the ridge-analysis path (:func:`ridge`), as in rsm.
    """
    return ridge(rs, dist, ascent=ascent)


__all__ = ["canonical", "canonical_path", "steepest", "ridge", "CanonicalResult",
           "linear_and_quadratic", "DEFAULT_THRESHOLD_FRACTION"]
