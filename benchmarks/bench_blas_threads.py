"""Why ``doe`` runs its arithmetic on one BLAS thread: a Gaussian-process fit on 1 and on N threads.

The fit is the one refinement makes of every component (``surrogate.gp.fit_gp``: scikit-learn's
``GaussianProcessRegressor``, Matérn 5/2 with ARD, 5 restarts) on ``n`` runs of a smooth
3-factor response, timed under ``threadpoolctl.threadpool_limits(1)`` and
``threadpool_limits(N)`` (N = the cores) in the same process, alternately, best of
``--repeat``. Printed per ``n``: both times, their ratio (threaded / one thread; above 1
means threads cost), and whether the posterior means and standard deviations at 2000 points
are bit-identical between the two. With ``--busy`` a second process spins on one core
meanwhile (what a simulation, a second test worker or another program does to a threaded
BLAS). The load average is printed: the machine may be shared.

    python benchmarks/bench_blas_threads.py [--n 60 120 250 500] [--repeat 3] [--busy]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _spin(stop) -> None:
    while not stop.is_set():
        pass


def _data(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (n, 3))
    # the larger of two smooth mechanisms, as the cable lift's peak effort is
    y = np.maximum(np.sin(2.0 * X[:, 0]) + X[:, 1] ** 2, 0.8 + 0.5 * X[:, 2] - 0.3 * X[:, 0] * X[:, 1])
    return X, y


def _fit(X, y):
    from sklearn.gaussian_process import GaussianProcessRegressor

    from surrogate._gp_kernel import _kernel

    return GaussianProcessRegressor(kernel=_kernel(X.shape[1]), alpha=1e-8, normalize_y=True,
                                    n_restarts_optimizer=5, random_state=0).fit(X, y)


def main() -> None:
    import warnings

    from threadpoolctl import threadpool_limits

    warnings.simplefilter("ignore")  # the optimiser's convergence notes: the same under both counts

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[60, 120, 250, 500])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--busy", action="store_true", help="spin a second process on one core meanwhile")
    args = ap.parse_args()
    cores = len(os.sched_getaffinity(0))
    stop = mp.Event()
    spinner = mp.Process(target=_spin, args=(stop,), daemon=True) if args.busy else None
    if spinner is not None:
        spinner.start()
    print("load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()),
          f"; {cores} cores; {'one core kept busy' if args.busy else 'nothing else started'}")
    Xq = np.random.default_rng(1).uniform(-1.0, 1.0, (2000, 3))
    _fit(*_data(20))  # imports and first-call costs out of the timings
    try:
        for n in args.n:
            X, y = _data(n)
            best = {1: np.inf, cores: np.inf}
            pred = {}
            for r in range(args.repeat):
                for threads in ((1, cores) if r % 2 == 0 else (cores, 1)):  # alternate which goes first
                    with threadpool_limits(limits=threads, user_api="blas"):
                        t = time.perf_counter()
                        gpr = _fit(X, y)
                        best[threads] = min(best[threads], time.perf_counter() - t)
                        pred[threads] = gpr.predict(Xq, return_std=True)
            same = all(np.array_equal(a, b) for a, b in zip(pred[1], pred[cores]))
            print(f"n = {n:5d}: 1 thread {best[1]:7.3f} s, {cores} threads {best[cores]:7.3f} s, "
                  f"ratio {best[cores] / best[1]:5.2f}; predictions {'bit-identical' if same else 'differ'}",
                  flush=True)
    finally:
        stop.set()
        if spinner is not None:
            spinner.join()


if __name__ == "__main__":
    main()
