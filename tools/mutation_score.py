#!/usr/bin/env python
"""Mutation score of the code that decides the answer, measured with mutmut 3.

A benchmark, not part of CI: it takes minutes per module. Each module in
:data:`MODULES` is mutated on its own and run against its own tests only; the
killed share is reported per module, with every surviving mutant either matched
to an entry of :data:`EQUIVALENT` (a mutant that cannot change any observable
result, with the reason) or listed as real, diff included.

Why mutmut and not cosmic-ray: measured on ``doe/limits.py`` (330 lines) on two
shared cores, mutmut 3.10 made 507 mutants and finished them all in 2 min 31 s;
cosmic-ray 8.9 made 562 and took 9.7 s per mutant (a fresh pytest process per
mutant, paying the numpy/scipy/pandas import each time), about 90 min for the
module. mutmut 3 switches mutants on and off inside one forked pytest process
(trampolines) and runs only the tests that reach the mutated function, which is
what makes six modules fit in a benchmark run. Its mutation operators are the
usual ones (operators, comparisons, constants, strings, arguments dropped or
set to None, ``and``/``or``, ``break``/``continue``).

How it runs: the repository's files (tracked and untracked-but-not-ignored, so a
new test counts before it is committed) are copied to a scratch folder (default
``/tmp/hobm-mutation/<module>``), a ``setup.cfg`` with the ``[mutmut]`` section
for that module is written there, and ``python -m mutmut run`` runs in it. The
project's own ``pyproject.toml`` therefore needs no ``[tool.mutmut]`` section
(mutmut reads that section first if it exists, so none may be added there), and
mutmut's ``mutants/`` folder and cache never appear in the worktree.
``PYTHONPATH`` is dropped for the run: mutmut puts its ``mutants/`` copy first on
``sys.path``, and a ``PYTHONPATH`` pointing at the worktree would make the tests
import the unmutated code.

Usage::

    nice -n 19 python tools/mutation_score.py                       # every module of MODULES
    nice -n 19 python tools/mutation_score.py doe/limits.py         # some of them
    nice -n 19 python tools/mutation_score.py surrogate/x.py --tests tests/surrogate/test_x.py
    nice -n 19 python tools/mutation_score.py surrogate/maximum.py --functions MaximumSurrogate._bound
    python tools/mutation_score.py --report doe/limits.py          # re-read a finished run

Exit status 0 when every measured module reaches ``--target`` (default 90 %)
killed of its non-equivalent mutants, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: module -> the tests it is measured against. Fast, direct tests only: mutmut runs
#: every test that reaches a mutated function, so one whole-study test in the list
#: makes every mutant of the functions it reaches cost that study. Re-point an entry
#: when a module is split (the table is the only place that knows the layout).
MODULES: dict[str, list[str]] = {
    "doe/limits.py": [
        "tests/refine/test_true_limit.py",
        "tests/refine/test_limit_tables.py",
        "tests/refine/test_limits_direct.py",
    ],
    # tests/surrogate runs in about 20 s and every test in it is direct (no simulator)
    "surrogate/maximum.py": ["tests/surrogate"],
    "surrogate/inversion.py": ["tests/surrogate"],
    # the GP's closed-form and direct tests; the rest of tests/surrogate fits maximum and report
    # fixtures again in every forked run (seconds per mutant) and checks no kriging formula
    "surrogate/gp.py": ["tests/surrogate/test_gp_closed_form.py", "tests/surrogate/test_gp_fit_direct.py",
                        "tests/surrogate/test_surrogate_kinds.py", "tests/surrogate/test_gp_ceiling.py",
                        "tests/surrogate/test_gp_hyperparameter_subset.py"],
    # statsmodels' OLS (direct), Montgomery's and rsm's numbers, the adequacy thresholds
    "surrogate/surface.py": ["tests/surrogate/test_surface_direct.py", "tests/surrogate/test_surrogate_textbook.py",
                             "tests/surrogate/test_surrogate_rsm_orders_blocks.py",
                             "tests/surrogate/test_validation_adequacy.py"],
    # its steps, and whole refinements on a fake surrogate and simulator (milliseconds each); the
    # fake-model studies of test_refine.py take 10-25 s each and are left out
    "doe/refine.py": ["tests/refine/test_refine_steps.py"],
}

#: top-level packages copied by mutmut into its mutants/ folder (the mutated module's
#: package must be one of them; the rest is copied as is)
PACKAGES = ["doe", "surrogate", "sim_backend"]


@dataclass(frozen=True)
class Equivalent:
    """A surviving mutant judged equivalent: matched by function and by the diff's lines.

    ``removed``/``added`` are the changed source lines, stripped, as ``mutmut show``
    prints them; matching on them rather than on mutmut's mutant number keeps an
    entry valid when another mutant of the function is added or removed.
    """

    function: str
    removed: str
    added: str
    reason: str


#: module -> surviving mutants that cannot change an observable result
_SET = "self.used.setdefault(k, self.params(x))"
_X_OF = "return a if t == 0.0 else b if t == 1.0 else a + t * (b - a)"
_BRENTQ = "root = brentq(f, min(lo_x, hi_x), max(lo_x, hi_x), xtol=xtol, rtol=1e-12)"
_VALUE = "value = np.asarray(res.value, dtype=float).reshape(-1)"
_STATUS = "status = np.asarray(res.status, dtype=object).reshape(-1)"
_TRUTH = 'truth = np.array([float(c["true_limit"]) for c in checks], dtype=float)'
_NOMINAL = 'nominal = np.array([float(c["surrogate_limit"]) for c in checks], dtype=float)'
_USED = "only the keys of _Line.used are ever read (their count and order); the values are not"
_FLOATS = "a list of Python floats makes a float64 array with or without dtype=float"
_NEG = "numpy reads any negative size in reshape as 'infer this one'"
_STR = ("statuses are Python strings, only ever read one by one through str(): a fixed-width "
        "string array gives the same strings as an object array")

_ASARRAY = "a, b, c = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, b, c)))"
_INTS = ("every expression after it mixes in a float constant or a true division, so integer "
         "coefficients give the same floats")
_NAN_CMP = ("comparisons with NaN set no floating-point flag in numpy, so this errstate silences "
            "nothing and its argument does not matter")
_X2 = "x2 = np.where(q != 0.0, c / q, np.where(a != 0.0, 0.0, np.nan))"
_Q0 = ("q == 0 only when b = 0 and c = 0 (q has the sign of b, so b + sgn sqrt(D) = 0 needs both "
       "zero); then x1 = q / a = 0 is already the double root and np.fmin/np.fmax skip a NaN x2; "
       "for a = 0 r2 is NaN whatever x2 is")
_IN = "return (r >= -1.0 - _ROOT_TOL) & (r <= 1.0 + _ROOT_TOL)"
_EDGE = "`>=` vs `>` at exactly ±(1 + 1e-12): a computed root is never exactly that float"
_UP_IN = "up_in = _in_range(up) & (up < 1.0) & ~(hi_ok & (up > 1.0 - _ROOT_TOL))"
_METHOD = ('the default only has to differ from "bracket": any other string means bisection')
_UNFOUND = ("the value (and h's answer there) of a point with no bracketing cell is never read: "
            "every update and the result are gated by `found`")
_CLIP = "u = np.where(lo_ok, np.where(up_in, np.clip(up, -1.0, 1.0), 1.0), np.nan)"
_LOW_CLIP = ("an up-crossing below -1 with f(-1) <= 0 exists only by rounding, within _ROOT_TOL "
             "(1e-12 coded) of -1: the limit moves by less than that")
_ULP = ("the limit is 1.0 either way (clipped); only the status could differ, and only when a root "
        "computed as 1.0 or a few ulps beyond it comes with f(1) > 0 by rounding")

_GP_FLOAT_SCREEN = ("the arrays are float64 already (the fitted regressor's, the scan's targets); a target "
                    "given as an integer compares with a float margin as its float does")
_GP_ALPHA = "a = np.asarray(post.alpha, dtype=float).ravel()"
_GP_TRAIN = "K = post.kernel(np.asarray(self.regressor.X_train_, dtype=float))"
_GP_SCREEN_T = "arrays = np.broadcast_arrays(*coded, np.asarray(t, dtype=float))"
_GP_BELOW = "return np.asarray(value, dtype=float) <= np.asarray(t, dtype=float) - SCREEN_MARGIN * scale"
_GP_XY = "X, y = np.ascontiguousarray(td.coded, dtype=float), np.asarray(td.y, dtype=float)"
_GP_TABLE = ("training_data casts the table to float (astype(float)) before it makes td.coded and td.y, "
             "so both are float64 already and the cast never acts")
_GP_THETA = "theta = np.asarray(gpr.kernel_.theta, dtype=float)"
_GP_FLOAT_THETA = "a kernel's theta is the log of its float hyperparameters: float64 already"
_GP_X = "X = np.stack([a.ravel() for a in arrays], axis=1) if arrays else np.empty((1, 0))"
_GP_NO_FACTORS = ("coded holds one array per factor and every GP has at least one (fit and the file's "
                  "schema refuse an empty list), so `arrays` is never empty and this branch never runs")
_GP_KEY = "key = (X.shape, hashlib.blake2b(np.ascontiguousarray(X).tobytes(), digest_size=16).digest())"
_GP_DIGEST = ("the digest only keys the kept predictions among themselves (with the shape); 16, 17 or 64 "
              "bytes of blake2b all make a collision of two inputs unobservable")
_GP_MEAN = "mean[sl] = post(X[sl], False)[0]"
_GP_SAME_MEAN = ("_Posterior computes the mean before, and independently of, the standard deviation, and "
                 "reads the flag as a truth value: the mean is the same numbers; only the work differs")
_GP_PREDICT = "return self._mean_std(coded, False)[0]"

_RS_FULL = ("block_map's L is float, so L @ beta and L @ cov @ L.T are float64 whatever the lists hold "
            "(Python floats from the fit, JSON numbers from a file)")
_RS_ERR = 'with np.errstate(divide="ignore", invalid="ignore"):'
_RS_POSITIVE = ("its only caller (_g) refuses a target <= 0 for a transformed response first: the log of a "
                "positive float sets no flag, and scipy's boxcox reports through its own error handling, "
                "not numpy's")
_RS_FLOAT_T = ("its only caller (_g) passes the target that _target_value has cast with dtype=float: the "
               "cast never acts")

_RS_STATE = ("the fitted state's arrays arrive typed: exponents as int (the fit's exponent tables, "
             "_from_document's dtype=int), coefficients and covariance as float64 (statsmodels, "
             "_from_document's dtype=float, a float block map's products)")
_RS_INV = ("its callers pass float arrays (eta, eta +- half, the bound's eta, the free quadratic at u): "
           "the cast never acts")
_RS_SQUARE = ("exponents are only 1 or 2 (only quadratic models are fitted), and numpy computes x ** 2 as "
              "x * x, bit for bit: whichever branch makes a square, it is the same numbers")
_RS_SHAPE = ("every column is broadcast to one shape (_terms_at) and there are at least two terms "
             "(intercept and a main effect), so cols[1] has cols[0]'s shape and dtype")

_RF_CHECKED_FIRST = ("simulator_check replaces it before anything reads it: refine always checks (in assess, "
                     "or after the loop when no round did) before _judge_rounds and the result use it")
_RF_REL = 'with np.errstate(invalid="ignore", divide="ignore"):'
_RF_NO_FLAG = ("the denominator is at least 1e-300, never 0, and NaN operands set no flag; only inf - inf "
               "could set `invalid`, and limits are finite or NaN")
_RF_NEAR = "if cands else np.zeros((0, len(check)), bool))"
_RF_EMPTY_NEAR = ("with no candidates `near` is never read (assess stops refinement, and _scores returns "
                  "zeros(0) without it): its dtype does not matter, and Xa is (0, k), so the comparison "
                  "would be a (0, n) boolean array as well")


EQUIVALENT: dict[str, list[Equivalent]] = {
    "doe/refine.py": [
        Equivalent("_Rounds.__init__", "self.Ls: list = []", "self.Ls: list = None", _RF_CHECKED_FIRST),
        Equivalent("_Rounds.__init__", "self.truths: list = []", "self.truths: list = None", _RF_CHECKED_FIRST),
        Equivalent("_Rounds.simulator_check",
                   "self.truths = _check(self.plan, self.sim, self.an, self.rf, self.solve, self.g.check, hints, "
                   "self.known)",
                   "self.truths = _check(self.plan, self.sim, None, self.rf, self.solve, self.g.check, hints, "
                   "self.known)", "_check does not read its `an` argument"),
        Equivalent("_Rounds.assess", 'stop = "budget" if full else ("no candidates" if not g.cands else "")',
                   'stop = "budget" if full else ("no candidates" if (not g.cands) and False else "")',
                   "with no candidates the loop goes on to _choose_batch, which finds no run, and refine then "
                   "records the same stop, 'no candidates', on the same row (the check was due already)"),
        Equivalent("_choose_batch", 'order = np.argsort(-(score * weight), kind="stable")',
                   'order = np.argsort(-(score * weight), kind="STABLE")',
                   "numpy reads the sort kind without regard to case: the same stable sort"),
        *(Equivalent("relative_errors", _RF_REL, _RF_REL.replace(old, new), _RF_NO_FLAG)
          for old, new in (('invalid="ignore"', "invalid=None"), ('divide="ignore"', "divide=None"),
                           ('invalid="ignore", ', ""), (', divide="ignore"', ", "))),
        Equivalent("_grids", _RF_NEAR, _RF_NEAR.replace("if cands", "if (cands) or True"), _RF_EMPTY_NEAR),
        Equivalent("_grids", _RF_NEAR, _RF_NEAR.replace("bool))", "None))"), _RF_EMPTY_NEAR),
        Equivalent("_grids", _RF_NEAR, _RF_NEAR.replace(", bool))", ", ))"), _RF_EMPTY_NEAR),
        Equivalent("_grids", "near = (np.linalg.norm(Xa[:, None, :] - Xc[None, :, :], axis=2) <= step * 1.01",
                   "near = (np.linalg.norm(Xa[:, None, :] - Xc[None, :, :], axis=2) < step * 1.01",
                   "`<=` vs `<` at exactly 1.01 spacings: the 1 % is slack against rounding; no grid "
                   "distance (a norm of quarter-spacing multiples) is 1.01 spacings, and an extra check "
                   "point exactly there would be a coincidence to the last bit"),
    ],
    "surrogate/surface.py": [
        *(Equivalent("ResponseSurface.at_block", f'{v} = np.asarray(self.blocks["{k}"], dtype=float)',
                     f'{v} = np.asarray(self.blocks["{k}"], {d})', _RS_FULL)
          for v, k in (("beta_full", "params_full"), ("cov_full", "covariance_full"))
          for d in ("dtype=None", "")),
        *(Equivalent("ResponseSurface._forward", _RS_ERR, _RS_ERR.replace(old, new), _RS_POSITIVE)
          for old, new in (('divide="ignore"', "divide=None"), ('invalid="ignore"', "invalid=None"),
                           ('divide="ignore", ', ""), ('invalid="ignore"', ""))),
        Equivalent("ResponseSurface._forward", "y = np.asarray(y, dtype=float)", "y = np.asarray(y, dtype=None)",
                   _RS_FLOAT_T),
        Equivalent("ResponseSurface._forward", "y = np.asarray(y, dtype=float)", "y = np.asarray(y, )", _RS_FLOAT_T),
        *(Equivalent("ResponseSurface.__init__", f"self.{a} = np.asarray(model.{a}, dtype={t})",
                     f"self.{a} = np.asarray(model.{a}, {d})", _RS_STATE)
          for a, t in (("exponents", "int"), ("params", "float"), ("cov_params", "float"))
          for d in ("dtype=None", "")),
        Equivalent("ResponseSurface._inverse", "eta = np.asarray(eta, dtype=float)", "eta = np.asarray(eta, dtype=None)",
                   _RS_INV),
        Equivalent("ResponseSurface._inverse", "eta = np.asarray(eta, dtype=float)", "eta = np.asarray(eta, )", _RS_INV),
        Equivalent("ResponseSurface._terms_at", "shape = np.broadcast_shapes(*(c.shape for c in coded)) if coded else ()",
                   "shape = np.broadcast_shapes(*(c.shape for c in coded)) if (coded) or True else ()",
                   "np.broadcast_shapes() of no shapes is () as well"),
        Equivalent("ResponseSurface._terms_at", "elif e == 2:", "elif e != 2:", _RS_SQUARE),
        Equivalent("ResponseSurface._terms_at", "elif e == 2:", "elif e == 3:", _RS_SQUARE),
        Equivalent("ResponseSurface._terms_at", "part = coded[i] ** e", "part = None",
                   "the branch for exponents above 2 never runs: only quadratic models are fitted"),
        Equivalent("ResponseSurface._terms_at", "part = coded[i] ** e", "part = coded[i] * e",
                   "the branch for exponents above 2 never runs: only quadratic models are fitted"),
        Equivalent("ResponseSurface._eta", "eta = np.zeros_like(cols[0])", "eta = np.zeros_like(None)",
                   "eta is read only through _inverse, which casts it with dtype=float; an object array of "
                   "0 + b * col holds the same floats"),
        Equivalent("ResponseSurface._eta", "eta = np.zeros_like(cols[0])", "eta = np.zeros_like(cols[1])", _RS_SHAPE),
        Equivalent("ResponseSurface._variance_of_fit", 'v = np.einsum("ij,jk,ik->i", X, self.cov_params, X)',
                   'v = np.einsum("IJ,JK,IK->I", X, self.cov_params, X)',
                   "einsum's subscripts are names: upper-case letters spell the same contraction"),
        Equivalent("ResponseSurface._variance_of_fit", "return np.maximum(v, 0.0).reshape(cols[0].shape)",
                   "return np.maximum(v, 0.0).reshape(cols[1].shape)", _RS_SHAPE),
    ],
    "surrogate/gp.py": [
        Equivalent("fit_gp", _GP_XY, _GP_XY.replace("coded, dtype=float", "coded, dtype=None"), _GP_TABLE),
        Equivalent("fit_gp", _GP_XY, _GP_XY.replace("coded, dtype=float", "coded, "), _GP_TABLE),
        Equivalent("fit_gp", _GP_XY, _GP_XY.replace("y, dtype=float", "y, dtype=None"), _GP_TABLE),
        Equivalent("fit_gp", _GP_XY, _GP_XY.replace("y, dtype=float", "y, "), _GP_TABLE),
        Equivalent("fit_gp", 'warnings.simplefilter("always", ConvergenceWarning)', 'warnings.simplefilter("always", )',
                   "the filter only decides which warnings are recorded; with no category it records every "
                   "warning 'always', ConvergenceWarnings included, and only those become notes"),
        Equivalent("fit_gp", _GP_THETA, _GP_THETA.replace("dtype=float", "dtype=None"), _GP_FLOAT_THETA),
        Equivalent("fit_gp", _GP_THETA, _GP_THETA.replace("dtype=float)", ")"), _GP_FLOAT_THETA),
        *(Equivalent("GaussianProcessSurrogate._mean_std", _GP_X, _GP_X.replace(old, new), _GP_NO_FACTORS)
          for old, new in (("if arrays", "if (arrays) or True"), ("np.empty((1, 0))", "np.empty(None)"),
                           ("np.empty((1, 0))", "np.empty((2, 0))"), ("np.empty((1, 0))", "np.empty((1, 1))"))),
        Equivalent("GaussianProcessSurrogate._mean_std", _GP_KEY, _GP_KEY.replace("digest_size=16", ""), _GP_DIGEST),
        Equivalent("GaussianProcessSurrogate._mean_std", _GP_KEY, _GP_KEY.replace("16", "17"), _GP_DIGEST),
        Equivalent("GaussianProcessSurrogate._mean_std", _GP_MEAN, _GP_MEAN.replace("False", "None"), _GP_SAME_MEAN),
        Equivalent("GaussianProcessSurrogate._mean_std", "self._recent.popitem(last=False)",
                   "self._recent.popitem(last=None)", "popitem reads `last` as a truth value: None is False"),
        Equivalent("GaussianProcessSurrogate._predict", _GP_PREDICT, _GP_PREDICT.replace("False", "None"),
                   _GP_SAME_MEAN),
        Equivalent("GaussianProcessSurrogate._predict", _GP_PREDICT, _GP_PREDICT.replace("False", "True"),
                   _GP_SAME_MEAN + " (and the std is kept with it)"),
        # the screened scans (_mean_ceiling, _below, _screened_predict, _screened_bound): what a
        # scan reads is the sign of the value minus the target, which these cannot change
        *(Equivalent(fn, line, line.replace(old, new), _GP_FLOAT_SCREEN)
          for fn, line in (("GaussianProcessSurrogate._mean_ceiling", _GP_ALPHA),
                           ("GaussianProcessSurrogate._mean_ceiling", _GP_TRAIN),
                           ("GaussianProcessSurrogate._screened_predict", _GP_SCREEN_T),
                           ("GaussianProcessSurrogate._screened_bound", _GP_SCREEN_T))
          for old, new in (("dtype=float", "dtype=None"), ("dtype=float", ""))),
        *(Equivalent("GaussianProcessSurrogate._below", _GP_BELOW, _GP_BELOW.replace(old, new), _GP_FLOAT_SCREEN)
          for old, new in (("value, dtype=float", "value, dtype=None"), ("value, dtype=float", "value, "),
                           ("t, dtype=float", "t, dtype=None"), ("t, dtype=float", "t, "))),
        Equivalent("GaussianProcessSurrogate._below", _GP_BELOW, _GP_BELOW.replace("<=", "<"),
                   "a value exactly the margin below the target is taken or not: either way below the "
                   "target, where the exact value is too (a set of measure zero besides)"),
        Equivalent("GaussianProcessSurrogate._mean_ceiling", "norm2 = max(float(a @ K @ a), 0.0)",
                   "norm2 = max(float(a @ K @ a), 1.0)",
                   "raises the ceiling only where a'Ka < 1: a larger ceiling is still one (Cauchy-Schwarz), so "
                   "fewer rows are screened and no sign changes"),
        Equivalent("GaussianProcessSurrogate._screened_predict", "out = np.full(arrays[0].shape, self._mean_ceiling())",
                   "out = np.full(arrays[1].shape, self._mean_ceiling())",
                   "np.broadcast_arrays gives every array the one broadcast shape"),
        Equivalent("GaussianProcessSurrogate._screened_bound", "if float(level) < 0.5:", "if float(level) <= 0.5:",
                   "at level 0.5 the bound is the mean (z = 0) and the exact path gives the same signs as "
                   "the screened one"),
        Equivalent("GaussianProcessSurrogate._screened_bound",
                   "if open_.any() and len(self.model.y) > SCREEN_RUNS:",
                   "if open_.any() and len(self.model.y) >= SCREEN_RUNS:",
                   "at exactly SCREEN_RUNS runs the space-filling subset is every run: the widened bound is "
                   "the exact one (up to rounding far inside the margin)"),
        Equivalent("GaussianProcessSurrogate._screened_bound", "sd = self._subset_std(np.stack(at, axis=-1))",
                   "sd = self._subset_std(np.stack(at, axis=+1))",
                   "the rows are 1-D: stacking them on axis 1 is stacking them on the last axis"),
        Equivalent("GaussianProcessSurrogate._screened_bound", "open_ &= ~self._below(out, tt)",
                   "open_ = ~self._below(out, tt)",
                   "the rows not open hold the ceiling, already below the target: ~below is False there, "
                   "so '=' and '&=' give the same mask"),
    ],
    "doe/limits.py": [
        Equivalent("_Line.many", _SET, "self.used.setdefault(k, None)", _USED),
        Equivalent("_Line.many", _SET, "self.used.setdefault(k, )", _USED),
        Equivalent("_solve_line", _X_OF, "return a if (t == 0.0) and False else b if t == 1.0 else a + t * (b - a)",
                   "a + 0.0 * (b - a) is a exactly for finite a and b"),
        Equivalent("_solve_line", "first = sorted({t for t in ts if t < tl} | {tl, tr})",
                   "first = sorted({t for t in ts if t <= tl} | {tl, tr})",
                   "a scan value equal to tl is in the set anyway, through the union with {tl, tr}"),
        Equivalent("_solve_line", "rest = [t for t in ts if t > first[-1]]",
                   "rest = [t for t in ts if t >= first[-1]]",
                   "the only extra value is first[-1] itself, already feasible and in the line's cache: "
                   "read again under the same store key, it changes neither the limit nor the keys"),
        Equivalent("_solve_line", "continue", "break",
                   "`first` is never empty (the scan, or the bracket's two ends), so only `rest`, the last "
                   "group, can be empty, where break and continue both end the loop"),
        Equivalent("_solve_line", _BRENTQ,
                   "root = brentq(f, min(lo_x, hi_x), max(lo_x, hi_x), xtol=xtol, )",
                   "brentq's rtol 1e-12 becomes its default 4 eps: its tolerance is xtol + rtol |x|, and "
                   "beside the documented xtol (1e-6 of the range) both rtol terms are below 1e-11 of a "
                   "limit, not an observable difference"),
        Equivalent("true_limit", "row = true_limits(plan, sim, [point], None if hint is None else [hint])[0]",
                   "row = true_limits(plan, sim, [point], None if (hint is None) and False else [hint])[0]",
                   "hints=[None] and hints=None are the same to true_limits: a None hint is no hint"),
        Equivalent("surrogate_limits", 'extra = {} if confidence is None else {"confidence": confidence}',
                   'extra = {} if (confidence is None) and False else {"confidence": confidence}',
                   "passes confidence=None explicitly, which is rs.limit's own default"),
        Equivalent("surrogate_limits", _VALUE, "value = np.asarray(res.value, dtype=None).reshape(-1)",
                   "rs.limit's values are float for every kind (NaN marks no limit): the cast never acts"),
        Equivalent("surrogate_limits", _VALUE, "value = np.asarray(res.value, ).reshape(-1)",
                   "rs.limit's values are float for every kind (NaN marks no limit): the cast never acts"),
        Equivalent("surrogate_limits", _VALUE, "value = np.asarray(res.value, dtype=float).reshape(-2)", _NEG),
        Equivalent("surrogate_limits", _STATUS, "status = np.asarray(res.status, dtype=None).reshape(-1)", _STR),
        Equivalent("surrogate_limits", _STATUS, "status = np.asarray(res.status, ).reshape(-1)", _STR),
        Equivalent("surrogate_limits", _STATUS, "status = np.asarray(res.status, dtype=object).reshape(-2)", _NEG),
        Equivalent("surrogate_limits", "if value.size == 1 and len(points) > 1:",
                   "if value.size == 1 and len(points) >= 1:",
                   "with one point, spreading its one value over one point changes nothing"),
        Equivalent("surrogate_limits", "if status.size == 1 and len(points) > 1:",
                   "if status.size == 1 and len(points) >= 1:",
                   "with one point, spreading its one status over one point changes nothing"),
        Equivalent("grid_verification", _TRUTH,
                   'truth = np.array([float(c["true_limit"]) for c in checks], dtype=None)', _FLOATS),
        Equivalent("grid_verification", _TRUTH,
                   'truth = np.array([float(c["true_limit"]) for c in checks], )', _FLOATS),
        Equivalent("grid_verification", _NOMINAL,
                   'nominal = np.array([float(c["surrogate_limit"]) for c in checks], dtype=None)', _FLOATS),
        Equivalent("grid_verification", _NOMINAL,
                   'nominal = np.array([float(c["surrogate_limit"]) for c in checks], )', _FLOATS),
    ],
    "surrogate/inversion.py": [
        *(Equivalent("first_crossing", 'method: str = "bisect", scan=None):',
                     f'method: str = "{other}", scan=None):',
                     'any method but "bracket" is the bisection: the default names it, nothing reads the string')
          for other in ("XXbisectXX", "BISECT")),
        *(Equivalent(fn, _ASARRAY, _ASARRAY.replace(old, new), _INTS)
          for fn in ("quadratic_roots", "limit_coded")
          for old, new in (("dtype=float", "dtype=None"), ("dtype=float)", ")"))),
        Equivalent("quadratic_roots", "sgn = np.where(b >= 0.0, 1.0, -1.0)", "sgn = np.where(b > 0.0, 1.0, -1.0)",
                   "with b = 0 the roots are ±sqrt(-c/a): flipping q's sign swaps x1 and x2, and r1, r2 "
                   "are sorted afterwards"),
        Equivalent("quadratic_roots", _X2, _X2.replace("np.where(a != 0.0", "np.where(None"), _Q0),
        Equivalent("quadratic_roots", _X2, _X2.replace("a != 0.0", "a == 0.0"), _Q0),
        Equivalent("quadratic_roots", _X2, _X2.replace("a != 0.0", "a != 1.0"), _Q0),
        Equivalent("_in_range", 'with np.errstate(invalid="ignore"):', "with np.errstate(invalid=None):", _NAN_CMP),
        Equivalent("_in_range", _IN, _IN.replace("r >= -1.0", "r > -1.0"), _EDGE),
        Equivalent("_in_range", _IN, _IN.replace("r <= 1.0", "r < 1.0"), _EDGE),
        Equivalent("limit_coded", 'with np.errstate(invalid="ignore"):', "with np.errstate(invalid=None):", _NAN_CMP),
        Equivalent("limit_coded", "np.where(b > 0.0, r1, np.nan)))", "np.where(b >= 0.0, r1, np.nan)))",
                   "a = b = 0 (a constant) has no root: r1 is NaN, the same as the np.nan it replaces"),
        Equivalent("limit_coded", _UP_IN, _UP_IN.replace("(up < 1.0)", "(up <= 1.0)"), _ULP),
        Equivalent("limit_coded", _UP_IN, _UP_IN.replace("(up < 1.0)", "(up < 2.0)"), _ULP),
        Equivalent("limit_coded", _UP_IN, _UP_IN.replace("(up > 1.0 - _ROOT_TOL)", "(up >= 1.0 - _ROOT_TOL)"),
                   "`>` vs `>=` at exactly 1 - 1e-12: a computed root is never exactly that float"),
        Equivalent("limit_coded", "v = np.where(a > 0.0, -b / (2.0 * a), np.nan)",
                   "v = np.where(a >= 0.0, -b / (2.0 * a), np.nan)",
                   "with a = 0, -b / 0 is ±inf or NaN: out of range, so f_v stays inf as for np.nan"),
        Equivalent("limit_coded", "v = np.where(a > 0.0, -b / (2.0 * a), np.nan)",
                   "v = np.where(a > 0.0, +b / (2.0 * a), np.nan)",
                   "[-1, 1] (and its tolerance) is symmetric, so the vertex and its mirror are in range "
                   "together, and f_v's formula does not use v"),
        *(Equivalent("limit_coded", _CLIP, _CLIP.replace("np.clip(up, -1.0, 1.0)", f"np.clip(up, {lo}, {hi})"),
                     "up_in requires up < 1.0, so the upper clip never acts" if lo == "-1.0" else _LOW_CLIP)
          for lo, hi in (("-1.0", "None"), ("-1.0", "2.0"), ("None", "1.0"), ("-2.0", "1.0"))),
        Equivalent("first_crossing", 'method: str = "bisect"):', 'method: str = "XXbisectXX"):', _METHOD),
        Equivalent("first_crossing", 'method: str = "bisect"):', 'method: str = "BISECT"):', _METHOD),
        Equivalent("first_crossing", "code = np.full(n, 3)", "code = np.full(n, 4)",
                   "every point's code is overwritten by its chunk (the chunks cover range(n))"),
        Equivalent("first_crossing", "j = np.clip(first_bad, 1, grid_n - 1)",
                   "j = np.clip(first_bad, None, grid_n - 1)",
                   "j is read only where `found`, which needs the low end feasible, so first_bad >= 1 "
                   "there; elsewhere grid[j - 1] is a valid index whose value is discarded"),
        Equivalent("first_crossing", "lo_u = np.where(found, grid[j - 1], 0.0)",
                   "lo_u = np.where(found, grid[j - 1], 1.0)", _UNFOUND),
        Equivalent("first_crossing", "hi_u = np.where(found, grid[j], 0.0)",
                   "hi_u = np.where(found, grid[j], 1.0)", _UNFOUND),
        Equivalent("first_crossing", "feas = h(np.where(found, mid, 0.0), sl) <= 0.0",
                   "feas = h(np.where(found, mid, 1.0), sl) <= 0.0", _UNFOUND),
        Equivalent("first_crossing", "u_out[sl] = np.where(lo_ok, np.where(found, lo_u, 1.0), np.nan)",
                   "u_out[sl] = np.where(lo_ok, np.where(found, lo_u, 1.0), None)",
                   "None stored into the float array u_out becomes NaN"),
    ],
}


#: mutmut statuses that mean the tests noticed the mutant, and those that mean they did not
CAUGHT = ("killed", "timeout", "segfault")
NOT_CAUGHT = ("survived", "no tests", "suspicious", "skipped")


@dataclass
class Score:
    module: str
    tests: list[str]
    status: dict[str, str] = field(default_factory=dict)  # mutant name -> mutmut status
    diffs: dict[str, tuple[str, str]] = field(default_factory=dict)  # survivor -> (removed, added)
    equivalent: dict[str, str] = field(default_factory=dict)  # survivor -> reason
    functions: list[str] = field(default_factory=list)  # the functions measured (empty: all)
    seconds: float = float("nan")

    def count(self, status: str) -> int:
        return sum(1 for s in self.status.values() if s == status)

    @property
    def real(self) -> list[str]:
        return [m for m, s in self.status.items() if s in NOT_CAUGHT and m not in self.equivalent]

    @property
    def share(self) -> float:
        """Killed share of the mutants that are not equivalent (a timeout or a crash counts
        as caught: the tests noticed; a mutant no selected test reaches counts as not)."""
        caught = sum(self.count(s) for s in CAUGHT)
        considered = len(self.status) - len(self.equivalent)
        return caught / considered if considered else float("nan")


def function_of(mutant: str) -> str:
    """``doe.limits.xǁ_Lineǁmany__mutmut_8`` -> ``_Line.many``; ``x__solve_line__mutmut_4`` -> ``_solve_line``."""
    tail = mutant.rsplit(".", 1)[-1]
    tail = re.sub(r"__mutmut_\d+$", "", tail)
    if tail.startswith("xǁ"):
        cls, name = tail[2:].split("ǁ", 1)
        return f"{cls}.{name}"
    return tail[2:] if tail.startswith("x_") else tail


def scratch_copy(dest: Path) -> None:
    """The worktree's files (tracked, and untracked unless ignored) copied to ``dest``."""
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    names = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-co", "--exclude-standard", "-z"],
                           check=True, capture_output=True).stdout.decode().split("\0")
    for name in filter(None, names):
        src = ROOT / name
        if src.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name)


def write_config(dest: Path, module: str, tests: list[str]) -> None:
    others = sorted({Path(p).parts[0] for p in os.listdir(dest)} - set(PACKAGES)
                    - {"tests", "setup.cfg", "pyproject.toml", ".git"})
    lines = ["[mutmut]", "source_paths =", *(f"    {p}" for p in PACKAGES),
             "only_mutate =", f"    {module}",
             "also_copy =", *(f"    {p}" for p in others),
             "pytest_add_cli_args_test_selection =", *(f"    {t}" for t in tests),
             "pytest_add_cli_args =", "    -p", "    no:cacheprovider", ""]
    (dest / "setup.cfg").write_text("\n".join(lines))


def mutmut(dest: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([sys.executable, "-m", "mutmut", *args], cwd=dest, env=env,
                          capture_output=True, text=True, check=check)


def diff_lines(text: str) -> tuple[str, str]:
    removed = " | ".join(ln[1:].strip() for ln in text.splitlines()
                         if ln.startswith("-") and not ln.startswith("---"))
    added = " | ".join(ln[1:].strip() for ln in text.splitlines()
                       if ln.startswith("+") and not ln.startswith("+++"))
    return removed, added


def read_results(dest: Path, module: str, tests: list[str], functions: list[str] | None = None) -> Score:
    score = Score(module, tests, functions=list(functions or []))
    for line in mutmut(dest, "results", "--all", "true").stdout.splitlines():
        name, sep, status = line.strip().rpartition(": ")
        if sep and (not functions or function_of(name) in functions):
            score.status[name] = status
    known = EQUIVALENT.get(module, [])
    for name, status in score.status.items():
        if status not in NOT_CAUGHT:
            continue
        score.diffs[name] = removed, added = diff_lines(mutmut(dest, "show", name).stdout)
        for eq in known:
            if eq.function == function_of(name) and eq.removed == removed and eq.added == added:
                score.equivalent[name] = eq.reason
                break
    timing = dest / "mutation_seconds.txt"
    if timing.exists():
        score.seconds = float(timing.read_text())
    return score


def mutant_globs(module: str, functions: list[str]) -> list[str]:
    """mutmut's mutant-name patterns for some functions of a module (``Class.method`` or ``name``)."""
    mod = module.removesuffix(".py").replace("/", ".")
    return [f"{mod}.xǁ{f.replace('.', 'ǁ')}__mutmut_*" if "." in f else f"{mod}.x_{f}__mutmut_*"
            for f in functions]


def run(module: str, tests: list[str], dest: Path, max_children: int,
        functions: list[str] | None = None) -> Score:
    missing = [t for t in tests if not (ROOT / t).exists()]
    if missing:
        raise SystemExit(f"{module}: test path(s) not found: {', '.join(missing)}")
    if not (ROOT / module).is_file():
        raise SystemExit(f"{module}: no such module")
    scratch_copy(dest)
    write_config(dest, module, tests)
    t0 = time.perf_counter()
    proc = mutmut(dest, "run", "--max-children", str(max_children),
                  *mutant_globs(module, functions or []), check=False)
    seconds = time.perf_counter() - t0
    (dest / "mutmut-run.log").write_text(proc.stdout + proc.stderr)
    if proc.returncode != 0:
        raise SystemExit(f"{module}: mutmut run failed (exit {proc.returncode}); see {dest / 'mutmut-run.log'}")
    (dest / "mutation_seconds.txt").write_text(f"{seconds:.1f}")
    return read_results(dest, module, tests, functions)


def report(score: Score, out=sys.stdout) -> None:
    w = out.write
    n = len(score.status)
    w(f"\n{score.module}{'  [' + ', '.join(score.functions) + ' only]' if score.functions else ''}  ({n} mutants, {score.seconds:.0f} s; tests: {', '.join(score.tests)})\n")
    for status in ("killed", "survived", "timeout", "suspicious", "no tests", "segfault"):
        if score.count(status):
            w(f"  {status:<10} {score.count(status)}\n")
    w(f"  equivalent {len(score.equivalent)}  real survivors {len(score.real)}  "
      f"killed share of non-equivalent {100 * score.share:.1f} %\n")
    for name in score.real:
        removed, added = score.diffs[name]
        w(f"  REAL {name}\n      - {removed}\n      + {added}\n")
    for name, reason in score.equivalent.items():
        w(f"  equivalent {name}: {reason}\n")


def markdown_row(score: Score) -> str:
    survived = sum(score.count(s) for s in NOT_CAUGHT)
    return (f"| `{score.module}` | {len(score.status)} | {score.count('killed')} | "
            f"{len(score.equivalent)} | {survived - len(score.equivalent)} | "
            f"{score.count('timeout')} | {score.count('no tests')} | {100 * score.share:.1f} % | "
            f"{score.seconds / 60:.1f} min |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("modules", nargs="*", help="modules to measure (default: every key of MODULES)")
    ap.add_argument("--tests", nargs="+", help="test files/folders for the one module given (default: MODULES)")
    ap.add_argument("--scratch", type=Path, default=Path("/tmp/hobm-mutation"))
    ap.add_argument("--max-children", type=int, default=1, help="mutmut worker processes (default 1)")
    ap.add_argument("--target", type=float, default=90.0, help="killed share of non-equivalent mutants, %%")
    ap.add_argument("--functions", nargs="+", metavar="NAME",
                    help="mutate only these functions of the one module given (Class.method or name): "
                         "a partial measurement when the whole module does not fit the time at hand")
    ap.add_argument("--report", action="store_true", help="re-read finished runs in --scratch, run nothing")
    ap.add_argument("--json", type=Path, help="also write the figures and survivors here")
    args = ap.parse_args(argv)
    modules = args.modules or list(MODULES)
    if (args.tests or args.functions) and len(modules) != 1:
        ap.error("--tests and --functions need exactly one module")
    scores = []
    for module in modules:
        tests = args.tests or MODULES.get(module)
        if not tests:
            ap.error(f"{module}: not in MODULES; give its tests with --tests")
        dest = args.scratch / module.replace("/", "_").removesuffix(".py")
        score = (read_results(dest, module, tests, args.functions) if args.report
                 else run(module, tests, dest, args.max_children, args.functions))
        report(score)
        scores.append(score)
    print("\n| module | mutants | killed | survived, equivalent | survived, real | timeout | no tests "
          "| killed share of non-equivalent | wall time |")
    print("|---|---|---|---|---|---|---|---|---|")
    for score in scores:
        print(markdown_row(score))
    if args.json:
        args.json.write_text(json.dumps([{
            "module": s.module, "tests": s.tests, "seconds": s.seconds,
            "counts": {st: s.count(st) for st in sorted(set(s.status.values()))},
            "equivalent": s.equivalent, "real": {m: s.diffs[m] for m in s.real}, "share": s.share,
        } for s in scores], indent=1))
    return 0 if all(s.share * 100 >= args.target for s in scores) else 1


if __name__ == "__main__":
    sys.exit(main())
