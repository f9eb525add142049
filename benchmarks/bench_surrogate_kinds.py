"""Measure the GP libraries on the shipped problem: scikit-learn's GaussianProcessRegressor vs SMT's KRG.

Data from the real simulator (``studies/cable_lift_ccd.toml``'s fixed model and path):
Latin hypercubes of 40, 80 and 150 runs over friction 15-45 N*m, payload mass
20-40 kg, acceleration 0.6-2 m/s^2 (response ``peak_effort``), 200 held-out runs,
and the simulator's own 120 N acceleration limit on a 5 x 5 friction x mass grid
(scan of 29 levels, then 16 bisections: the first crossing). Both libraries get
a Matérn 5/2 kernel with one length scale per factor, a constant mean, 5
optimiser restarts with a fixed seed. Printed per library and size: fit time,
held-out RMSE and largest error [N], max and median relative limit error [%],
and whether two fits predict bit for bit alike. SMT is optional (skipped when
not installed). Run: ``python benchmarks/bench_surrogate_kinds.py`` (about 30 s).
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import pandas as pd
from scipy.stats import qmc

import surrogate
from sim_backend.cable_lift import CableLiftBackend

FIXED = {"column": [0.0, 0.0], "column_height": 2.5, "elbow": "right",
         "start": [1.3, 1.2, 1.0], "end": [2.3, -0.6, 1.0], "cruise_speed": 2.0, "dwell": 3.0}
RANGES = {"friction": (15.0, 45.0), "payload_mass": (20.0, 40.0), "acceleration": (0.6, 2.0)}
CODING = {"friction": (15.0, 45.0), "mass": (20.0, 40.0), "acceleration": (0.6, 2.0)}
TARGET = 120.0  # [N]


def _simulate(backend, prep, points) -> pd.DataFrame:
    out = backend.run_batch(prep, points, nthread=2)
    rows = [{"friction": p["friction"], "mass": p["payload_mass"], "acceleration": p["acceleration"],
             "peak_effort": o.responses.get("peak_effort", np.nan)} for p, o in zip(points, out)]
    return pd.DataFrame(rows)


def _lhs(n: int, seed: int) -> list[dict]:
    u = qmc.LatinHypercube(d=3, seed=seed).random(n)
    lo = np.array([r[0] for r in RANGES.values()])
    hi = np.array([r[1] for r in RANGES.values()])
    return [dict(zip(RANGES, map(float, row))) for row in lo + (hi - lo) * u]


def _true_limits(backend, prep, grid) -> np.ndarray:
    levels = np.linspace(*RANGES["acceleration"], 29)
    pts = [{"friction": f, "payload_mass": m, "acceleration": float(a)} for f, m in grid for a in levels]
    pe = _simulate(backend, prep, pts).peak_effort.to_numpy().reshape(len(grid), len(levels))
    ok = pe <= TARGET
    lim = np.where(ok.all(axis=1), levels[-1], np.nan)
    act = [i for i in range(len(grid)) if ok[i, 0] and not ok[i].all()]
    lo = {i: levels[np.argmin(ok[i]) - 1] for i in act}
    hi = {i: levels[np.argmin(ok[i])] for i in act}
    for _ in range(16):
        mids = {i: 0.5 * (lo[i] + hi[i]) for i in act}
        r = _simulate(backend, prep, [{"friction": grid[i][0], "payload_mass": grid[i][1],
                                       "acceleration": mids[i]} for i in act]).peak_effort
        for i, y in zip(act, r):
            (lo if y <= TARGET else hi)[i] = mids[i]
    for i in act:
        lim[i] = lo[i]
    return lim


def _smt(train: pd.DataFrame):
    from smt.surrogate_models import KRG

    rs = surrogate.fit(train, list(CODING), "peak_effort", coding=CODING)  # only for the coding
    X = np.stack(rs._coded({f: train[f].to_numpy() for f in CODING}), axis=1)
    m = KRG(corr="matern52", poly="constant", theta0=[1e-1] * 3, n_start=5, seed=0, print_global=False)
    m.set_training_values(X, train.peak_effort.to_numpy())
    m.train()
    return lambda Z: m.predict_values(Z).ravel(), rs


def main() -> None:
    warnings.filterwarnings("ignore")
    backend = CableLiftBackend()
    prep = backend.prepare(FIXED)
    t0 = time.perf_counter()
    trains = {n: _simulate(backend, prep, _lhs(n, seed)) for n, seed in ((40, 11), (80, 12), (150, 1))}
    test = _simulate(backend, prep, _lhs(200, 99))
    grid = [(f, m) for f in np.linspace(15, 45, 5) for m in np.linspace(20, 40, 5)]
    truth = _true_limits(backend, prep, grid)
    F = np.array([g[0] for g in grid])
    M = np.array([g[1] for g in grid])
    print(f"simulator data: {time.perf_counter() - t0:.1f} s")
    try:
        import smt  # noqa: F401
        libs = ("scikit-learn", "smt-krg")
    except ImportError:
        libs = ("scikit-learn",)
        print("SMT not installed: scikit-learn only")
    print(f"{'library':13s} {'runs':>4s} {'fit s':>6s} {'rmse N':>7s} {'max N':>7s} "
          f"{'lim max %':>9s} {'lim med %':>9s}  deterministic")
    for lib in libs:
        for n, train in trains.items():
            if lib == "scikit-learn":
                t = time.perf_counter()
                rs = surrogate.fit(train, list(CODING), "peak_effort", kind="gp", coding=CODING)
                ft = time.perf_counter() - t
                again = surrogate.fit(train, list(CODING), "peak_effort", kind="gp", coding=CODING)
                pred = rs.predict(test)
                det = np.array_equal(pred, again.predict(test))
                lim = rs.limit("acceleration", TARGET, friction=F, mass=M).value
            else:
                t = time.perf_counter()
                f, rs = _smt(train)
                ft = time.perf_counter() - t
                g, _ = _smt(train)
                Xt = np.stack(rs._coded({c: test[c].to_numpy() for c in CODING}), axis=1)
                pred = f(Xt)
                det = np.array_equal(pred, g(Xt))
                lim = []
                for fi, mi in zip(F, M):  # the same first-crossing rule, on SMT's prediction
                    a = np.linspace(-1, 1, 2801)
                    Z = np.column_stack([np.full_like(a, (fi - 30) / 15), np.full_like(a, (mi - 30) / 10), a])
                    ok = f(Z) <= TARGET
                    v = 1.0 if ok.all() else (np.nan if not ok[0] else a[np.argmin(ok) - 1])
                    lim.append(1.3 + 0.7 * v)
                lim = np.array(lim)
            err = pred - test.peak_effort.to_numpy()
            rel = np.abs(lim - truth) / truth * 100
            print(f"{lib:13s} {n:4d} {ft:6.2f} {np.sqrt(np.mean(err ** 2)):7.3f} {np.abs(err).max():7.3f} "
                  f"{np.nanmax(rel):9.2f} {np.nanmedian(rel):9.2f}  {det}")


if __name__ == "__main__":
    main()
