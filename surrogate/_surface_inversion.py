"""The quadratic's inversions: with every factor but one fixed it is a quadratic in the free one.

:class:`QuadraticInversion` gives :class:`surrogate.surface.ResponseSurface` its
hooks ``_limit``, ``_window`` and ``_optimum``: the closed forms of
:mod:`surrogate.inversion` on the free quadratic's coefficients, and for a
conservative limit the first crossing of the one-sided prediction bound, whose
variance is a quartic in the free factor.
"""

from __future__ import annotations

import numpy as np

from surrogate import inversion as inv
from surrogate.errors import SurrogateError
from surrogate.quantiles import t_ppf

# Grid resolution of the bracketed solve for the conservative (bounded) limit.
# 64 steps, then 42 halvings: 2/64/2^42 < 1e-14 in coded units.
_BOUND_GRID = 65
_BISECTIONS = 42


class QuadraticInversion:
    """Limits, windows and optima of a quadratic surface (a mixin of :class:`surrogate.surface.ResponseSurface`)."""

    def _free_quadratic(self, k: int, coded: list[np.ndarray]):
        """Coefficients ``a, b, c`` of eta as a quadratic in coded factor ``k``, and the monomials."""
        cols = self._terms_at(coded, skip=k)
        coef = [np.zeros(cols[0].shape) for _ in range(3)]
        for b, col, e in zip(self.params, cols, self.exponents[:, k]):
            if e > 2:  # pragma: no cover - only quadratic models are fitted
                raise SurrogateError("inversion needs a model at most quadratic in each factor")
            coef[e] = coef[e] + b * col
        return coef[2], coef[1], coef[0], cols

    def _g(self, t, shape):
        """The target on the model scale, broadcast to ``shape``."""
        if self.transform is not None and np.any(t <= 0):
            raise SurrogateError(
                f"target must be positive for a {self.transform} transformed response, got {t.tolist()!r}"
            )
        g = self._forward(t)
        return np.broadcast_to(g, np.broadcast_shapes(g.shape, shape))

    def _against_target(self, k, coded, t):
        """The free quadratic of factor ``k`` and the target, broadcast together (limit, window)."""
        a, b, c, cols = self._free_quadratic(k, coded)
        g = self._g(t, coded[0].shape)
        a, b, c, g = np.broadcast_arrays(a, b, c, g)
        return a, b, c, g, cols

    def _limit(self, k, coded, t, side, level):
        """Closed form: the first up-crossing of the free quadratic (bounded: scan and bisection)."""
        a, b, c, g, cols = self._against_target(k, coded, t)
        # the lower limit is the upper limit of the mirrored range, u -> -u
        mirror = -1.0 if side == "lower" else 1.0
        if level is None:
            u, code = inv.limit_coded(a, mirror * b, c - g)
            bound = np.full(a.shape, np.nan)
        else:
            u, code, bound_eta = self._limit_bounded(k, a, b, c, g, cols, level, mirror)
            bound = self._inverse(bound_eta)
        u = mirror * u
        value = self._u_to_natural(u, k)
        # the quadratic in u is the model itself: no second pass over the terms
        predicted = self._inverse(a * u * u + b * u + c)
        return value, predicted, code, bound

    def _limit_bounded(self, k, a, b, c, g, cols, level, mirror=1.0):
        """First crossing of eta(u) + t sqrt(s² + x(u)' C x(u)) <= g from u = -1, vectorised.

        ``mirror=-1`` solves in the mirrored variable -u (the odd powers of u
        change sign): the caller negates the answer for the smallest u.
        """
        if self.df_resid <= 0:
            raise SurrogateError("no residual degrees of freedom: a prediction bound cannot be computed")
        tq = t_ppf(level, self.df_resid)
        e = self.exponents[:, k]
        W = np.stack([np.broadcast_to(col, a.shape).ravel() for col in cols], axis=1)
        # x(u)' C x(u) is a quartic in u: collect its coefficients once per point.
        pair = e[:, None] + e[None, :]
        q = [np.einsum("ij,jk,ik->i", W, np.where(pair == d, self.cov_params, 0.0), W)
             for d in range(5)]
        q = [qd * mirror**d for d, qd in enumerate(q)]
        A, B, Cc, G = (v.ravel() for v in (a, mirror * b, c, g))

        def h(u, sl):
            # u has shape (m,) or (m, n_grid); per-point coefficients broadcast over the grid
            ex = (slice(None),) + (None,) * (u.ndim - 1)
            var = q[4][sl][ex]
            for d in (3, 2, 1, 0):  # Horner
                var = var * u + q[d][sl][ex]
            eta = (A[sl][ex] * u + B[sl][ex]) * u + Cc[sl][ex]
            return eta + tq * np.sqrt(np.maximum(var, 0.0) + self.scale) - G[sl][ex]

        n = A.size
        u, code = inv.first_crossing(h, n, grid_n=_BOUND_GRID, bisections=_BISECTIONS)
        fb = h(np.where(np.isnan(u), 0.0, u), slice(0, n))
        bound = np.where(np.isnan(u), np.nan, fb + G)
        return u.reshape(a.shape), code.reshape(a.shape), bound.reshape(a.shape)

    def _window(self, k, coded, t):
        a, b, c, g, _ = self._against_target(k, coded, t)
        return inv.window_coded(a, b, c - g)

    def _optimum(self, k, coded):
        a, b, c, _ = self._free_quadratic(k, coded)
        u, code = inv.optimum_coded(a, b, c)
        return u, self._inverse(a * u * u + b * u + c), code
