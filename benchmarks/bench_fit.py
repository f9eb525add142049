"""Time the quadratic fit and its diagnostics against plain least squares, and the GP fit.

For n = 16, 100, 1000, 10000 runs of a 3-factor Latin hypercube (a smooth
effort-like response plus noise), it times what ``doe run`` does after the
simulations (``doe/campaign/fit.py``): ``surrogate.fit`` (OLS, ANOVA, lack of
fit, influence measures, PRESS, canonical analysis), ``validate`` on 50 held-out
runs, ``summary`` and ``save``. The baseline, measured in the same run on the same
data, is ``numpy.linalg.lstsq`` on the 10-term quadratic design matrix (building
the matrix included): the floor of any least-squares fit. The target: the
1000-run fit and diagnostics in <= 0.3 s on 2 cores.

The GP kind (scikit-learn, ``restarts=5``) is timed on 150 and 300 runs against
scikit-learn's own ``GaussianProcessRegressor.fit`` with the same kernel and
starts (what the kind adds: the leave-one-out statistics and the rebuilt predictor).

Median of ``REPEATS`` runs each. Run: ``python benchmarks/bench_fit.py``
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import qmc

import surrogate
from surrogate._polynomial import design_matrix, quadratic_exponents, to_coded

CODING = {"friction": (15.0, 45.0), "mass": (20.0, 40.0), "acceleration": (0.6, 2.0)}
REPEATS = 5


def _table(n: int, seed: int = 1) -> pd.DataFrame:
    lo = np.array([v[0] for v in CODING.values()])
    hi = np.array([v[1] for v in CODING.values()])
    d = pd.DataFrame(qmc.scale(qmc.LatinHypercube(d=3, seed=seed).random(n), lo, hi), columns=list(CODING))
    f, m, a = d.friction, d.mass, d.acceleration
    rng = np.random.default_rng(seed)
    d["peak_effort"] = (40 + 2 * f + 0.9 * m * a + 9 * a + 0.12 * (f - 8) ** 2 + 1.5 * np.sin(2 * a)
                        + rng.normal(0.0, 0.5, n))
    return d


def _median(fn, repeats: int = REPEATS) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def bench_quadratic(folder: Path) -> None:
    lo = np.array([v[0] for v in CODING.values()])
    hi = np.array([v[1] for v in CODING.values()])
    exps = quadratic_exponents(3)
    held = _table(50, seed=7)
    print("quadratic: surrogate.fit + validate + summary + save (what doe run does) vs numpy lstsq")
    print(f"{'runs':>7} {'lstsq [s]':>11} {'fit [s]':>9} {'+ diagnostics [s]':>18} {'ratio':>8}")
    for n in (16, 100, 1000, 10000):
        d = _table(n)
        Z, y = d[list(CODING)].to_numpy(), d["peak_effort"].to_numpy()

        def plain():
            np.linalg.lstsq(design_matrix(to_coded(Z, lo, hi), exps), y, rcond=None)

        def fit_only():
            surrogate.fit(d, list(CODING), "peak_effort", coding=CODING)

        def everything():
            rs = surrogate.fit(d, list(CODING), "peak_effort", coding=CODING)
            rs.validate(held)
            rs.summary()
            rs.save(folder / "surrogate.json")

        everything()  # warm-up (imports, caches)
        t_plain = _median(plain)
        t_fit = _median(fit_only)
        t_all = _median(everything)
        print(f"{n:>7} {t_plain:>11.5f} {t_fit:>9.4f} {t_all:>18.4f} {t_all / t_plain:>8.0f}x")


def bench_gp() -> None:
    from sklearn.gaussian_process import GaussianProcessRegressor

    from surrogate._gp_kernel import _kernel

    print("\ngp (restarts=5): surrogate.fit(kind='gp') vs scikit-learn's GaussianProcessRegressor.fit")
    print(f"{'runs':>7} {'sklearn [s]':>12} {'kind [s]':>9} {'ratio':>7}")
    lo = np.array([v[0] for v in CODING.values()])
    hi = np.array([v[1] for v in CODING.values()])
    for n in (150, 300):
        d = _table(n)
        X = np.ascontiguousarray(to_coded(d[list(CODING)].to_numpy(), lo, hi))  # as the kind holds it
        y = d["peak_effort"].to_numpy()

        def plain():
            GaussianProcessRegressor(kernel=_kernel(3), alpha=1e-8, normalize_y=True, n_restarts_optimizer=5,
                                     random_state=0).fit(X, y)

        def kind():
            surrogate.fit(d, list(CODING), "peak_effort", kind="gp", coding=CODING)

        kind()
        t_plain = _median(plain, 3)
        t_kind = _median(kind, 3)
        print(f"{n:>7} {t_plain:>12.3f} {t_kind:>9.3f} {t_kind / t_plain:>7.2f}")


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        bench_quadratic(Path(tmp))
    bench_gp()


if __name__ == "__main__":
    main()
