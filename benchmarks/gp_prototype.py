"""A scikit-learn Gaussian process with the surrogate interface refinement needs (a prototype).

Stands in for ``surrogate.fit(..., kind="gp")`` in the refinement tests and in
``bench_limit_accuracy.py`` until that kind is on main; the product goes
through ``surrogate.fit``. Matérn 5/2 with one length scale per factor (ARD)
on coded factors, a small fitted nugget, normalised response, deterministic
optimiser restarts. ``limit`` follows the first-crossing rule on a scan of
the range refined by bisection; ``confidence`` uses mean + z std.
"""

from __future__ import annotations

import json
import warnings
from types import SimpleNamespace

import numpy as np
from scipy import stats
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

_SCAN = 129
_BISECTIONS = 40


class GPPrototype:
    def __init__(self, data, factors, response, coding, restarts: int = 1):
        self.factors, self.response = list(factors), response
        self.coding = {f: tuple(map(float, coding[f])) for f in self.factors}
        self._lo = np.array([self.coding[f][0] for f in self.factors])
        self._hi = np.array([self.coding[f][1] for f in self.factors])
        X = self._coded(data[self.factors].to_numpy(float))
        y = data[response].to_numpy(float)
        k = len(self.factors)
        kernel = (ConstantKernel(1.0, (1e-3, 1e3))
                  * Matern(length_scale=np.ones(k), length_scale_bounds=(1e-2, 1e2), nu=2.5)
                  + WhiteKernel(1e-6, (1e-10, 1e-2)))
        with warnings.catch_warnings():  # a nugget at its bound is expected: the data are exact
            warnings.simplefilter("ignore")
            self.gp = GaussianProcessRegressor(kernel, normalize_y=True,
                                               n_restarts_optimizer=restarts,
                                               random_state=0).fit(X, y)
        self.n = len(y)
        self.limit_check = None

    def _coded(self, Z):
        return 2.0 * (Z - self._lo) / (self._hi - self._lo) - 1.0

    def _X(self, values):
        arrs = np.broadcast_arrays(*[np.asarray(values[f], float) for f in self.factors])
        shape = arrs[0].shape
        return self._coded(np.stack([a.ravel() for a in arrs], axis=1)), shape

    def predict(self, **values):
        X, shape = self._X(values)
        return self.gp.predict(X).reshape(shape)

    def predict_std(self, **values):
        X, shape = self._X(values)
        return self.gp.predict(X, return_std=True)[1].reshape(shape)

    def limit(self, name, target=120.0, *, confidence=None, side="upper", **fixed):
        others = [f for f in self.factors if f != name]
        arrs = np.broadcast_arrays(*[np.asarray(fixed[f], float) for f in others])
        shape = arrs[0].shape
        P = np.stack([a.ravel() for a in arrs], axis=1) if others else np.zeros((1, 0))
        lo, hi = self.coding[name]
        a, b = (lo, hi) if side == "upper" else (hi, lo)
        z = 0.0 if confidence is None else stats.norm.ppf(confidence)
        j = self.factors.index(name)

        def h(x):  # x: (m, n) values of `name` for each of the m points
            m, n = x.shape
            Z = np.empty((m * n, len(self.factors)))
            Z[:, j] = x.ravel()
            for i, f in enumerate(others):
                Z[:, self.factors.index(f)] = np.repeat(P[:, i], n)
            mu, sd = self.gp.predict(self._coded(Z), return_std=True) if z else (
                self.gp.predict(self._coded(Z)), 0.0)
            return (mu + z * sd).reshape(m, n) - target

        m = P.shape[0]
        t = np.linspace(0.0, 1.0, _SCAN)
        xs = a + t[None, :] * (b - a) * np.ones((m, 1))
        ok = h(xs) <= 0.0
        first_bad = np.where(~ok.all(axis=1), np.argmax(~ok, axis=1), -1)
        value = np.full(m, np.nan)
        status = np.full(m, "inside", dtype=object)
        allf = first_bad == -1
        none = first_bad == 0
        value[allf], status[allf] = b, "all_feasible"
        status[none] = "none_feasible"
        inside = ~allf & ~none
        if inside.any():
            idx = first_bad[inside]
            tl, tr = t[idx - 1], t[idx]
            rows = np.flatnonzero(inside)
            for _ in range(_BISECTIONS):
                tm = 0.5 * (tl + tr)
                xm = a + tm * (b - a)
                # all midpoints at once: one row per point
                Zrow = np.empty((len(rows), len(self.factors)))
                Zrow[:, j] = xm
                for i, f in enumerate(others):
                    Zrow[:, self.factors.index(f)] = P[rows, i]
                if z:
                    mu, sd = self.gp.predict(self._coded(Zrow), return_std=True)
                else:
                    mu, sd = self.gp.predict(self._coded(Zrow)), 0.0
                feas = mu + z * sd - target <= 0.0
                tl, tr = np.where(feas, tm, tl), np.where(feas, tr, tm)
            value[rows] = a + tl * (b - a)
        if not shape:
            return SimpleNamespace(value=float(value[0]), status=str(status[0]))
        return SimpleNamespace(value=value.reshape(shape), status=status.reshape(shape))

    def save(self, path):
        doc = {"format": "gp-prototype (not loadable by surrogate.load)", "factors": self.factors,
               "response": self.response, "coding": self.coding, "kernel": str(self.gp.kernel_),
               "n": self.n, "limit_check": self.limit_check}
        with open(path, "w") as fh:
            json.dump(doc, fh, indent=1, default=str)


def fit_gp(data, factors, response, coding=None, **_ignored):
    """``surrogate.fit``-like entry point of the prototype."""
    return GPPrototype(data, factors, response, coding)
