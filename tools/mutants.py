"""Mutation check: put known faults into a copy of the tree, one at a time, and see the tests catch them.

    python tools/mutants.py --fast        # the CI subset (about 2 minutes on 2 cores)
    python tools/mutants.py               # every fault of the list (about 15 minutes)
    python tools/mutants.py --list        # the list, with why each fault matters
    python tools/mutants.py --stale       # only check every snippet and test path (no test run, 1 s)
    python tools/mutants.py --only after-stop-uses-motion-mask trajectory-decel-half

Each fault is (file, exact source snippet, replacement, tests to run, why it
matters). The tool copies the tree (the files git knows, committed or not) to
a temporary folder once, then for each fault replaces the snippet in the copy,
runs the fault's tests with ``PYTHONPATH`` pointing at the copy (never the
working tree, never the installed package), and restores the file. A fault
is

* ``caught`` when a test fails (or times out),
* ``SURVIVED`` when its tests pass with the fault in place: a blind spot,
* ``STALE`` when its snippet is no longer in the file (or is in it more than
  once): the code was refactored, update the snippet. Snippets are located by
  text, never by line number, so refactors show up here rather than silently
  mutating the wrong place.

Before any fault, the union of the selected tests runs once on the unmodified
copy; if that fails, nothing is reported (every fault would look caught).
Exit status: 0 when every fault is caught, 1 when one survived or is stale,
2 for a usage error or a failing baseline.

Why not mutmut: measured on this machine (2 cores), mutmut 3.8 generates 221
mutants for ``sim_backend/trajectory.py`` alone (about 10 000 for the code base),
runs a statistics pass over whole test folders first, and mutates only a
copy of the listed sources, so the MuJoCo model files and the other packages
must be declared to it; its first run here failed in that copy. A curated list
of faults that a user would feel (wrong physics, a wrong design, a wrong
statistic, a wrong limit, a stale result, a wrong report table), each run
against the few tests that should catch it, checks what matters in minutes.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Fault:
    id: str
    area: str  # physics, designs, statistics, inversion, store, report
    file: str
    find: str
    replace: str
    tests: tuple[str, ...]
    why: str
    fast: bool = False  # in the CI subset
    core: bool = False  # in the core set (--list marks it): 19 faults across every area, the least the check holds


SIM = "tests/sim/test_cable_lift_responses.py"
TRAJ = "tests/sim/test_trajectory.py"
CABLE = "tests/sim/test_cable_lift.py"
STALE = "tests/doe/test_stale_runs_real_models.py"
DESIGN = "tests/doe/test_design.py"
ADEQ = "tests/surrogate/test_validation_adequacy.py"
TEXTBOOK = "tests/surrogate/test_surrogate_textbook.py"
INV = "tests/surrogate/test_surrogate_inversion.py"
CLI_SUR = "tests/surrogate/test_surrogate_cli.py"
OPTIONS = "tests/surrogate/test_surrogate_fit_options.py"
PERSIST = "tests/surrogate/test_surrogate_persistence.py"
TABLES = "tests/report/test_report_tables.py"
KINDS = "tests/surrogate/test_surrogate_kinds.py"
GP = "tests/surrogate/test_gp_closed_form.py"
RSM = "tests/surrogate/test_surrogate_rsm_orders_blocks.py"
CANON = "tests/surrogate/test_surrogate_canonical_paths.py"
TRUE_LIMIT = "tests/refine/test_true_limit.py"
REFINE = "tests/refine/test_refine.py"
HARD = "tests/hardening/"
REPORT_CCD = "tests/report/test_report_ccd.py"
REPORT_OSC = "tests/report/test_report_oscillation.py"
CAMPAIGN = "tests/doe/test_campaign.py"
E2E = "tests/doe/test_end_to_end.py"
COUPLED = "tests/coupled/test_coupled.py"
COUPLED_DOCS = "tests/coupled/test_coupled_docs.py"
COUPLED_STRUCTURE = "tests/coupled/test_coupled_structure.py"
COLUMN_PEAKS = "tests/sim/test_column_peaks.py"
CLI_OK = "tests/cli/test_cli_success.py"
MAXK = "tests/surrogate/test_maximum_kind.py"
COEF_CI = "tests/surrogate/test_coefficient_intervals.py"
LOWER = "tests/surrogate/test_conservative_lower.py"
LIMIT_TABLES = "tests/refine/test_limit_tables.py"
SET_VALUES = "tests/cli/test_set_values.py"

F = Fault
FAULTS: list[Fault] = [
    # ------------------------------------------------------------------ physics
    F("joint2-takes-friction1", "physics", "sim_backend/cable_lift_batch.py",
      'frictionloss[r] = (v["friction1"], v["friction2"])', 'frictionloss[r] = (v["friction1"], v["friction1"])',
      (SIM,), "per-joint friction studies would silently simulate joint 1's friction on both joints",
      fast=True, core=True),
    F("after-stop-uses-motion-mask", "physics", "sim_backend/cable_lift_batch.py",
      '"peak_effort_after_stop": after,', '"peak_effort_after_stop": motion,',
      (SIM,), "peak_effort_after_stop would report the motion's peak, not the swing after the stop (Fig. 10)",
      fast=True, core=True),
    F("trajectory-decel-half", "physics", "sim_backend/trajectory.py",
      "sa[i2:i3] = -a", "sa[i2:i3] = -0.5 * a",
      (TRAJ,), "the runner's fast path would brake at half the rate: every effort wrong in the deceleration",
      fast=True, core=True),
    F("cable-fingerprint-omits-fixed", "store", "sim_backend/model.py",
      "        digest.update(json.dumps(resolved, sort_keys=True).encode())\n", "",
      (STALE,), "the fingerprint both real models share would omit the fixed parameters: a study changed "
      "in [model] or [trajectory] would reuse stale runs of the cable lift and the coupled model",
      fast=True, core=True),
    F("fingerprint-omits-sources", "store", "sim_backend/model.py",
      "            digest.update(Path(source).read_bytes())\n", "            pass\n",
      (f"{STALE}::test_every_model_file_enters_the_fingerprint",),
      "an edited MJCF model file would reuse the runs simulated with the old one"),
    F("gravity-sign-in-force-law", "physics", "sim_backend/cable_lift_batch.py",
      "    acc -= g\n", "    acc += g\n",
      (SIM,), "F = m (a + g) - T: the weight would add to the cable's lift instead of cancelling it", core=True),
    F("cable-pull-sign", "physics", "sim_backend/cable_lift_batch.py",
      "    force += cable\n", "    force -= cable\n",
      (SIM,), "the cable's pull would push: the robot's effort would double the weight"),
    F("balancer-underlifts", "physics", "sim_backend/cable_lift_batch.py",
      'biasprm[r, 0, 0] = -v["payload_mass"] * v["gravity"]',
      'biasprm[r, 0, 0] = -0.9 * v["payload_mass"] * v["gravity"]',
      (SIM,), "the ideal balancer would carry 90 % of the weight: a constant 10 % added to every effort"),
    F("joint2-takes-damping1", "physics", "sim_backend/cable_lift_batch.py",
      'damping[r] = (v["damping1"], v["damping2"])', 'damping[r] = (v["damping1"], v["damping1"])',
      (SIM,), "per-joint viscous damping would act with joint 1's value on both joints", core=True),
    F("per-joint-override-ignored", "physics", "sim_backend/cable_lift.py",
      "            if out[base + j] is None:\n", "            if True:\n",
      (SIM,), "friction1/friction2/damping1/damping2 would be ignored in favour of the common value"),
    F("horizontal-peak-uses-z", "physics", "sim_backend/cable_lift_batch.py",
      "(horizontal,) = peaks.phase_peaks(t, f[:, :2],", "(horizontal,) = peaks.phase_peaks(t, f[:, ::2],",
      (SIM,), "the horizontal effort would include the vertical component", core=True),
    F("motion-window-ends-early", "physics", "sim_backend/cable_lift_batch.py",
      "ta, tm = move.accel_time, move.motion_time", "ta, tm = move.accel_time, move.motion_time - 0.1",
      (SIM,), "the last 0.1 s of the braking would count as after the stop"),
    F("trace-accel-is-velocity", "physics", "sim_backend/cable_lift_batch.py",
      "pa = move.sample(t)[2]", "pa = move.sample(t)[1]",
      (SIM,), "the trace's payload_a* columns would hold the velocity"),
    F("trace-tension-sign", "physics", "sim_backend/cable_lift_batch.py",
      '"tension": -s[:, 10]', '"tension": s[:, 10]',
      (SIM,), "the trace's tension column would be negative"),
    F("trace-joint-rates-swapped", "physics", "sim_backend/cable_lift_batch.py",
      '"phi1_dot": s[:, 2], "phi2_dot": s[:, 3]', '"phi1_dot": s[:, 3], "phi2_dot": s[:, 2]',
      (CABLE,), "the trace's joint rates would belong to the other joint"),
    F("export-joint2-takes-friction1", "physics", "sim_backend/cable_lift.py",
      'spec.joint("phi2").frictionloss = v["friction2"]', 'spec.joint("phi2").frictionloss = v["friction1"]',
      (SIM,), "the exported MJCF would not hold the point's per-joint friction"),
    F("cruise-position-offset", "physics", "sim_backend/trajectory.py",
      "0.5 * a * ta**2 + v * (t - ta),", "0.5 * a * ta**2 + v * t,",
      (TRAJ,), "sample() would jump ahead at the start of the cruise phase"),
    F("motion-time-too-short", "physics", "sim_backend/trajectory.py",
      "return self.length / v + v / a", "return self.length / v + 0.5 * v / a",
      (TRAJ,), "the stop time would be early: the move would end before the payload arrives"),
    F("triangle-peak-speed", "physics", "sim_backend/trajectory.py",
      "np.sqrt(self.acceleration * self.length)", "np.sqrt(2.0 * self.acceleration * self.length)",
      (TRAJ,), "short (triangular) moves would overshoot their end point"),
    F("ik-elbow-flipped", "physics", "sim_backend/kinematics.py",
      "phi1 = np.arctan2(dy, dx) - np.arctan2(l2 * s2, l1 + l2 * c2)",
      "phi1 = np.arctan2(dy, dx) + np.arctan2(l2 * s2, l1 + l2 * c2)",
      (CABLE,), "the HOBM's start configuration would not put the tip above the payload"),
    F("hobm-jacobian-term", "physics", "sim_backend/kinematics.py",
      "j[..., 1, 0] = l1 * c1 + l2 * c12", "j[..., 1, 0] = l1 * c1",
      (CABLE,), "the HOBM Jacobian would miss link 2: the joint velocities along a path would be wrong"),
    F("coupled-transpose-sign", "physics", "sim_backend/coupled_method.py",
      "tau = tau_lm + coupled_dynamics.matvec(np.swapaxes(jl, 1, 2), force)",
      "tau = tau_lm - coupled_dynamics.matvec(np.swapaxes(jl, 1, 2), force)",
      (COUPLED_DOCS,), "the HOBM's load would be subtracted from the LWR's torques (paper Fig. 9)",
      fast=True, core=True),
    F("coupled-fingerprint-omits-hobm-mjcf", "store", "sim_backend/coupled.py",
      "sources = (lwr.LWR_XML, HOBM_XML)", "sources = (lwr.LWR_XML,)",
      (f"{STALE}::test_every_model_file_enters_the_fingerprint",),
      "the coupled model's fingerprint would leave out the HOBM's MJCF file: an edited telescopic HOBM "
      "would reuse the coupled runs simulated with the old one"),
    F("coupled-blend-acceleration", "physics", "sim_backend/coupled_method.py",
      "alpha = omega / tau\n", "alpha = 0.5 * omega / tau\n",
      (COUPLED,), "the paper's blended ramp would not reach its cruise rate: every torque wrong"),
    F("coupled-peak-max-without-hobm", "physics", "sim_backend/coupled.py",
      'out["peak_tau_max_hobm"] = max(out[f"peak_tau{i}_hobm"] for i in range(1, 7))',
      'out["peak_tau_max_hobm"] = max(out[f"peak_tau{i}"] for i in range(1, 7))',
      (COUPLED,), "the coupled DOE's response would leave out the HOBM"),
    F("coupled-christoffel-sign", "physics", "sim_backend/coupled_dynamics.py",
      'tau[:, 1] -= 0.5 * np.einsum("ki,ki->k", dphi, slope_rate)',
      'tau[:, 1] += 0.5 * np.einsum("ki,ki->k", dphi, slope_rate)',
      (COUPLED_STRUCTURE,), "the HOBM's structured dynamics would be wrong: its probe must refuse it, and a "
      "structure that never passes would leave every coupled run on the slow per-sample calls"),
    F("coupled-probe-accepts-anything", "physics", "sim_backend/coupled_dynamics.py",
      "return bool(np.all(np.isfinite(a))) and float(np.abs(a - b).max(initial=0.0)) <= PROBE_TOLERANCE * scale",
      "return True",
      (COUPLED_STRUCTURE,), "a model the structure does not fit (HOBM joint damping, a joint spring) would be "
      "evaluated with the wrong dynamics instead of MuJoCo's per-sample calls"),
    F("coupled-lwr-rotation-sense", "physics", "sim_backend/coupled_dynamics.py",
      "rot = _rotations(self.axis, theta1 - self.rest[0])", "rot = _rotations(self.axis, self.rest[0] - theta1)",
      (COUPLED_STRUCTURE,), "the flange would turn the wrong way about joint 1: the payload path, the HOBM's "
      "motion and every coupled torque wrong"),
    F("column-peaks-vertex-sign", "physics", "sim_backend/peaks.py",
      "top = np.where(curv < 0.0, y1 - slope * slope / (4.0 * np.where(curv < 0.0, curv, -1.0)), y1)",
      "top = np.where(curv < 0.0, y1 + slope * slope / (4.0 * np.where(curv < 0.0, curv, -1.0)), y1)",
      (COLUMN_PEAKS,), "a coupled torque's peak between two samples would be read below the samples' parabola"),
    # ------------------------------------------------------------------ designs
    F("coding-mirrored", "designs", "doe/design.py",
      "f.center + x * f.half_range", "f.center - x * f.half_range",
      (DESIGN,), "design.csv's natural and coded columns would contradict each other at axial and LHS points",
      fast=True, core=True),
    F("rotatable-alpha-square-root", "designs", "doe/designs/ccd.py",
      "return float((2.0**k) ** 0.25)", "return float((2.0**k) ** 0.5)",
      (DESIGN,), "a 'rotatable' CCD would not be rotatable (alpha 2.83 instead of 1.68 for k = 3)", core=True),
    F("orthogonal-alpha-formula", "designs", "doe/designs/ccd.py",
      "k * (1 + na0 / (2.0 * k))", "k * (1 + na0 / k)",
      (DESIGN,), "alpha = 'orthogonal' would not give orthogonal blocking"),
    F("numeric-alpha-not-applied", "designs", "doe/designs/ccd.py",
      "m[axial] = np.sign(m[axial]) * alpha", "m[axial] = np.sign(m[axial]) * 1.5",
      (DESIGN,), "a numeric alpha in the study would be ignored"),
    F("full-factorial-levels", "designs", "doe/designs/full_factorial.py",
      "2.0 * idx / (np.asarray(levels, dtype=float) - 1.0)", "2.0 * idx / np.asarray(levels, dtype=float)",
      (DESIGN,), "full-factorial levels would not reach the high end of the range"),
    F("lhs-not-centred", "designs", "doe/designs/lhs.py",
      "    return 2.0 * unit - 1.0\n", "    return unit\n",
      (DESIGN,), "an LHS design would cover only the upper half of each range", core=True),
    F("coded-column-is-natural", "designs", "doe/design.py",
      'table[f"{f.name}_coded"] = coded[f.name].to_numpy()', 'table[f"{f.name}_coded"] = natural[f.name].to_numpy()',
      (DESIGN,), "design.csv's _coded columns would repeat the natural values"),
    F("declared-bounds-ignored", "designs", "doe/design.py",
      "bad = ~((values >= lo) & (values <= hi))", "bad = ~((values >= lo) | (values <= hi))",
      ("tests/doe/test_study_errors.py",), "a design leaving the declared physical bounds would run anyway"),
    F("validation-seed-ignored", "designs", "doe/design.py",
      "seed=np.random.default_rng([seed, 0x5A11D])", "seed=np.random.default_rng([0, 0x5A11D])",
      (DESIGN,), "the validation set would not follow the study seed"),
    F("ccd-block-centres-in-axial-block", "designs", "doe/designs/ccd.py",
      "[1] * (2**k + nf0) + [2] * (2 * k + na0)", "[1] * (2**k) + [2] * (2 * k + nf0 + na0)",
      ("tests/doe/test_rsm_study.py::test_blocked_ccd_is_orthogonally_blocked",),
      "a blocked CCD's factorial-block centre points would be labelled block 2: the fitted block "
      "effect would be confounded with the centre"),
    # --------------------------------------------------------------- statistics
    F("rmse-pct-halved", "statistics", "surrogate/base.py",
      '"rmse_pct_of_range": 100.0 * rmse / span', '"rmse_pct_of_range": 50.0 * rmse / span',
      (ADEQ,), "the validation error would look half as large: an inadequate surface declared adequate",
      fast=True, core=True),
    F("max-error-threshold-doubled", "statistics", "surrogate/base.py",
      'if v["max_abs_error_pct_of_range"] > th["validation_max_err_pct_max"]:',
      'if v["max_abs_error_pct_of_range"] > 2 * th["validation_max_err_pct_max"]:',
      (ADEQ,), "a surface with a 20 % held-out error would be called adequate"),
    F("pred-r2-threshold-loosened", "statistics", "surrogate/surface.py",
      'if pr2 < th["pred_r2_min"]:', 'if pr2 < th["pred_r2_min"] - 0.2:',
      (ADEQ,), "a surface that predicts new runs poorly (predicted R² 0.7) would be called adequate"),
    F("pred-r2-not-press", "statistics", "surrogate/_fit.py",
      '"pred_r2": 1.0 - press / sst', '"pred_r2": 1.0 - 0.5 * press / sst',
      (ADEQ,), "predicted R² would overstate how well the surface predicts new runs", core=True),
    F("response-range-of-mean", "statistics", "surrogate/_data.py",
      "response_range=(float(np.min(self.y)), float(np.max(self.y))),",
      "response_range=(float(np.min(self.y)), float(np.mean(self.y))),",
      (ADEQ,), "validation errors would be given as a percentage of the wrong range"),
    F("canonical-interaction-not-halved", "statistics", "surrogate/_tables.py",
      "B[nz[0], nz[1]] = B[nz[1], nz[0]] = coef / 2.0", "B[nz[0], nz[1]] = B[nz[1], nz[0]] = coef",
      (TEXTBOOK, TABLES), "the stationary point and eigenvalues (canonical analysis) would be wrong", core=True),
    F("coding-centre-shifted", "statistics", "surrogate/_polynomial.py",
      "return (np.asarray(z, dtype=float) - 0.5 * (low + high)) / (0.5 * (high - low))",
      "return (np.asarray(z, dtype=float) - low) / (0.5 * (high - low))",
      (TEXTBOOK,), "the surrogate's coded units would be off: coefficients no longer Montgomery's"),
    F("validation-r2-about-zero", "statistics", "surrogate/base.py",
      "sst = float(np.sum((y - y.mean()) ** 2))", "sst = float(np.sum(y ** 2))",
      (ADEQ,), "the out-of-sample R² would be about zero instead of the held-out mean"),
    F("interval-uses-normal-quantile", "statistics", "surrogate/surface.py",
      "half = t_ppf(0.5 + 0.5 * level, self.df_resid) * np.sqrt(var)",
      "half = t_ppf(0.5 + 0.5 * level, 1e9) * np.sqrt(var)",  # t with infinite df: the normal
      (TEXTBOOK,), "confidence and prediction intervals would be too narrow for few residual degrees of freedom"),
    F("sequential-anova-not-sequential", "statistics", "surrogate/anova.py",
      "ssr = _ssr(np.hstack(cols), eta)", "ssr = _ssr(np.hstack([cols[0], M]), eta)",
      (f"{RSM}::test_unblocked_sequential_table_equals_rsm", f"{RSM}::test_blocked_sequential_anova_equals_rsm"),
      "the sequential ANOVA's rows would not be the drop in residual SS as each group joins the "
      "groups before it (rsm's anova table)"),
    F("canonical-threshold-absolute", "statistics", "surrogate/canonical.py",
      "threshold = DEFAULT_THRESHOLD_FRACTION * biggest", "threshold = DEFAULT_THRESHOLD_FRACTION",
      (CANON,), "the default ridge threshold would be 0.1 in absolute units, not a tenth of the largest "
      "|eigenvalue|: the stationary point would depend on the response's unit"),
    F("gp-predictor-not-normalised", "statistics", "surrogate/_gp_kernel.py",
      "normalize_y=True,\n                                    optimizer=None",
      "normalize_y=False,\n                                    optimizer=None",
      (GP,), "the GP rebuilt from its stored state (every fit, every reload) would drop normalize_y: "
      "its predictions and standard deviations would not be those of the fitted hyperparameters"),
    F("gp-length-scale-full-range", "statistics", "surrogate/gp.py",
      "l * 0.5 * (self._high[i] - self._low[i])", "l * (self._high[i] - self._low[i])",
      (GP,), "the GP's natural length scales (summary, surrogate.json) would be twice the true ones: "
      "coded units are half-ranges"),
    F("gp-loo-times-diagonal", "statistics", "surrogate/gp.py",
      "np.asarray(gpr.alpha_).ravel() / np.diag(kinv)", "np.asarray(gpr.alpha_).ravel() * np.diag(kinv)",
      (GP,), "the GP's leave-one-out residuals and predicted R² (its adequacy verdict) would be wrong"),
    # ---------------------------------------------------------------- inversion
    F("limit-takes-smaller-root", "inversion", "surrogate/inversion.py",
      "up = np.where(a > 0.0, r2,", "up = np.where(a > 0.0, r1,",
      (INV,), "the acceleration limit would be the smaller root: a limit too low (or too high when concave)",
      fast=True, core=True),
    F("limit-target-ignored-sign", "inversion", "surrogate/_surface_inversion.py",
      "u, code = inv.limit_coded(a, mirror * b, c - g)", "u, code = inv.limit_coded(a, mirror * b, c + g)",
      (CLI_SUR,), "the limit would be solved for -target", core=True),
    F("lower-side-not-mirrored", "inversion", "surrogate/_surface_inversion.py",
      'mirror = -1.0 if side == "lower" else 1.0', "mirror = 1.0",
      (INV,), "side = 'lower' (shortest motion time) would return the largest feasible value"),
    F("optimum-vertex-sign", "inversion", "surrogate/inversion.py",
      "        v = np.where(a > 0.0, -b / (2.0 * a), np.nan)\n    v_in",
      "        v = np.where(a > 0.0, b / (2.0 * a), np.nan)\n    v_in",
      (INV,), "the best friction would be the mirror image of the true one", core=True),
    F("window-convex-upper-root", "inversion", "surrogate/inversion.py",
      "hi1 = np.where(m, np.where(np.isnan(r2), r1, r2), hi1)", "hi1 = np.where(m, r1, hi1)",
      (CLI_SUR,), "the feasible friction window would collapse to a point"),
    F("confidence-bound-quantile", "inversion", "surrogate/_surface_inversion.py",
      "tq = t_ppf(level, self.df_resid)", "tq = t_ppf(1.0 - level, self.df_resid)",
      (INV,), "the 'conservative' limit would be optimistic"),
    F("range-end-reported-as-centre", "inversion", "surrogate/_query_inputs.py",
      "return np.where(u == 1.0, self._high[k], z)", "return np.where(u == 1.0, 0.5 * (self._low[k] + self._high[k]), z)",
      (OPTIONS,), "an all-feasible limit would be reported at the centre of the range"),
    F("quadratic-limit-last-crossing", "inversion", "surrogate/inversion.py",
      "np.where(up_in, np.clip(up, -1.0, 1.0), 1.0)", "np.where(up_in & ~hi_ok, np.clip(up, -1.0, 1.0), 1.0)",
      (f"{KINDS}::test_first_crossing_never_jumps_an_infeasible_band", INV),
      "a limit would jump an infeasible band and report the far end of the range when the prediction "
      "meets the target again there (the first-crossing rule)"),
    F("scan-limit-last-crossing", "inversion", "surrogate/inversion.py",
      "found = lo_ok & (first_bad < grid_n)", "found = lo_ok & (first_bad < grid_n) & ~ok[:, -1]",
      (f"{KINDS}::test_first_crossing_never_jumps_an_infeasible_band",),
      "the GP's limit would jump an infeasible band when the high end is feasible again",
      fast=True),
    F("simulator-limit-last-crossing", "inversion", "doe/limits.py",
      "            if v > 0.0:\n",
      "            if v > 0.0 and (last_ok is None or not any(w <= 0.0 for w in f.many([x_of(s) for s in ts "
      "if s > t]))):\n",
      (TRUE_LIMIT,), "the simulator's own limit (limit_check.csv, refinement's truth) would step over an "
      "infeasible band that is feasible again further on, and return the last crossing"),
    F("simulator-hint-skips-scan", "inversion", "doe/limits.py",
      "first = sorted({t for t in ts if t < tl} | {tl, tr})", "first = sorted({tl, tr})",
      (TRUE_LIMIT,), "a hint past an infeasible band (the surrogate's limit) would be trusted without "
      "scanning below it: the simulator's limit would be a later crossing"),
    F("refine-trains-on-check-grid", "inversion", "doe/refine.py",
      "            check_runs = self.simulator_check(v)\n",
      "            check_runs = self.simulator_check(v)\n"
      "            self.train = pd.concat([self.train, pd.DataFrame([{**p, an.solve: x, an.response: an.target} "
      "for p, x in zip(g.check, self.L) if np.isfinite(x)])[self.plan.study.factor_names + [an.response]]], "
      "ignore_index=True)\n"
      "            self.rs = self.fit(self.train)\n",
      (f"{REFINE}::test_quadratic_misses_the_kinked_limit_and_refinement_reaches_the_tolerance",),
      "refinement would train on the check grid's simulator limits: its errors there would no longer "
      "be out of sample and the tolerance would be met by construction"),
    F("refine-error-relative-to-surrogate", "inversion", "doe/refine.py",
      "np.abs(v - t) / np.maximum(np.abs(t), 1e-300)", "np.abs(v - t) / np.maximum(np.abs(v), 1e-300)",
      (f"{REFINE}::test_relative_error_is_against_the_simulator",),
      "refinement's relative error would be taken against the surrogate's limit, not the simulator's"),
    # -------------------------------------------------------------------- store
    F("surrogate-table-columns-unchecked", "store", "surrogate/_schema.py",
      "    missing = [c for c in required if c not in columns]\n", "    missing = []\n",
      ("tests/surrogate/test_surrogate_file_checks.py::test_hand_edited_file_names_file_and_field",),
      "a surrogate.json whose coefficient table lost a column would load, then crash in summary()"),
    F("maximum-statistics-unchecked", "store", "surrogate/maximum.py",
      "stats = _check_statistics(doc, [c.response for c in comps])",
      'stats = dict(doc.get("statistics") or {})',
      ("tests/surrogate/test_surrogate_file_checks.py::test_hand_edited_file_names_file_and_field",),
      "a hand-edited maximum-kind surrogate.json without its statistics would load, then crash in summary()"),
    F("run-key-rounds-values", "store", "doe/folder/store.py",
      'f"{k}={float(v)!r}"', 'f"{k}={float(v):.3g}"',
      (E2E,), "two nearby points (root-finding steps) would share one stored run", core=True),
    F("run-key-without-fingerprint", "store", "doe/folder/store.py",
      'return (fingerprint + "\\n" + ', 'return ("\\n" + ',
      (CAMPAIGN,), "a changed study would reuse the runs of the old one"),
    F("store-rounds-responses", "store", "doe/folder/store.py",
      "json.dumps({k: float(v) for k, v in r.responses.items()})",
      "json.dumps({k: round(float(v), 6) for k, v in r.responses.items()})",
      (CAMPAIGN,), "results.csv would no longer hold the simulator's numbers bit for bit"),
    F("store-checksum-not-checked", "store", "doe/folder/store.py",
      "ok = checksum == row_checksum(key, params, status, responses, reason, steps, kind)", "ok = True",
      (f"{HARD}test_store_integrity.py",),
      "a stored run edited by hand or damaged would be tabulated in results.csv instead of simulated again",
      fast=True),
    F("atomic-write-in-place", "store", "doe/folder/atomic.py",
      "    with atomic_path(path) as tmp:\n"
      "        # O_EXCL: never write through a file or link someone placed at the temporary name\n"
      "        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)\n",
      "    if True:\n"
      "        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)\n",
      (f"{HARD}test_atomic_writes.py",),
      "results, tables and surrogates would be written in place: a full disk or a crash would leave a "
      "truncated file instead of the old one"),
    F("safe-name-keeps-separators", "store", "doe/folder/atomic.py",
      'c in "_-+."', 'c in "_-+./"',
      (f"{HARD}test_safe_names.py",),
      "a factor or figure name with '../' would pass through as a path (writes outside the folder)"),
    F("manifest-keeps-foreign", "store", "doe/folder/manifest.py",
      'return e is not None and e.get("study") == study', "return e is not None",
      (f"{HARD}test_stale_outputs.py",),
      "a changed study run in an old folder would keep the old study's traces, surrogate and figures"),
    F("rerun-trusts-sizes-only", "store", "doe/rerun.py",
      "return all(_sha256(folder / n) == v[1] for n, v in files.items())", "return True",
      ("tests/doe/test_rerun_fast.py",),
      "a rerun would keep a table edited to the same size (answered from the run record, never made again)"),
    F("simulation-seconds-not-counted", "store", "doe/campaign/simulation.py",
      "            self.simulation_seconds += time.perf_counter() - t\n            yield item\n",
      "            yield item\n",
      ("tests/refine/test_simulation_seconds.py",),
      "simulation_seconds would miss the executor's batches: the time outside simulation would look larger"),
    # ------------------------------------------------------------------- report
    F("figure-reuse-ignores-png", "report", "doe/report/__init__.py",
      "if not man.is_fresh(png, fkey) or (svg and not man.is_fresh(svg_name, fkey)):",
      "if svg and not man.is_fresh(svg_name, fkey):",
      ("tests/report/test_figure_reuse.py",),
      "an edited or broken figure PNG would be embedded in a rebuilt report instead of being drawn again"),
    F("figure-worker-shares-font-offsets", "report", "doe/report/_style.py",
      "    _own_file_offsets()\n\n\ndef _own_file_offsets", "\n\ndef _own_file_offsets",
      ("tests/report/test_parallel_saves.py",),
      "forked figure workers would read each other's glyphs through shared font file offsets: a "
      "figure's bytes would depend on timing (stray glyph fragments, shifted labels)"),
    F("figure-worker-keeps-stale-transform-ids", "report", "doe/report/_style.py",
      "    TransformNode.__setstate__ = _rekey_transform_parents\n", "",
      ("tests/report/test_parallel_saves.py::test_a_worker_registers_each_unpickled_transform_under_its_own_id",),
      "an unpickled figure's transforms would keep the pickling process's ids as their parents' keys: "
      "now and then a worker's SVG would keep tick label offsets of the 150-dpi PNG"),
    F("refined-accuracy-borrows-limit-check", "report", "doe/report/answer.py",
      "    if sf.refined is not None:\n        # limit_check.csv of a refined folder",
      "    if False:\n        # limit_check.csv of a refined folder",
      ("tests/hardening_load/test_folder_edits.py::"
       "test_a_refined_folder_never_borrows_the_quadratics_limit_check_as_its_accuracy",),
      "a refined folder without grid points would print the paper's quadratic's limit error as the "
      "refined headline's accuracy"),
    F("refined-summary-optimum-from-quadratic", "report", "doe/report/summary.py",
      "            opt = head.optimum(r.tune, at=ofix)\n", "            opt = rs.optimum(r.tune, at=ofix)\n",
      ("tests/refine/test_refine_report.py::"
       "test_every_number_of_the_page_is_the_headline_surrogates_at_the_same_point",),
      "a refined folder's summary would name the paper's quadratic's best friction, not the refined headline's"),
    F("refined-summary-window-from-quadratic", "report", "doe/report/summary.py",
      "            win = head.window(r.tune, target=target, at=ofix)\n",
      "            win = rs.window(r.tune, target=target, at=ofix)\n",
      ("tests/refine/test_refine_report.py::"
       "test_every_number_of_the_page_is_the_headline_surrogates_at_the_same_point",),
      "a refined folder's summary would give the paper's quadratic's friction window, not the refined headline's"),
    F("report-folder-factor-range-unchecked", "report", "doe/report/folder_checks.py",
      "            if coded[j] > MAX_CODED:\n", "            if False:\n",
      ("tests/hardening_load/test_folder_edits.py::test_an_edited_table_is_one_line",),
      "a factor value typed wrong by orders of magnitude would end doe report in a matplotlib traceback"),
    F("limit-grid-at-target-plus-10", "report", "doe/report/sections_surface.py",
      "            res = rs.limit(r.solve, target=target, side=r.side, at=kw)\n",
      "            res = rs.limit(r.solve, target=target + 10, side=r.side, at=kw)\n",
      (TABLES,), "the report's limit-grid table would answer for a 130 N target", fast=True, core=True),
    F("optimum-table-window-target", "report", "doe/report/sections_surface.py",
      "        win = rs.window(r.tune, target=target, at=kw)\n",
      "        win = rs.window(r.tune, target=1.1 * target, at=kw)\n",
      (TABLES,), "the report's feasible window would be for another target"),
    F("summary-limit-off-nominal", "report", "doe/report/summary.py",
      "fixed = {f: nominal[f] for f in rs.factors if f != r.solve}",
      "fixed = {f: rs.coding[f][0] for f in rs.factors if f != r.solve}",
      (REPORT_CCD,), "the summary's headline limit would be at the low corner, not the nominal point"),
    F("braking-peak-includes-acceleration", "physics", "sim_backend/cable_lift_batch.py",
      '"peak_effort_braking": braking,', '"peak_effort_braking": max(accelerating, braking),',
      (SIM,), "the braking peak would include the acceleration's: the two mechanisms the maximum kind "
      "separates would be one"),
    F("gp-memo-hands-out-its-own-arrays", "inversion", "surrogate/gp.py",
      "return mean.reshape(shape).copy(), (std.reshape(shape).copy() if want_std else None)",
      "return mean.reshape(shape), (std.reshape(shape) if want_std else None)",
      ("tests/surrogate/test_gp_closed_form.py",),
      "a caller editing a GP's prediction would change the GP's next answer at the same points"),
    F("gp-posterior-unit-prior-variance", "statistics", "surrogate/_gp_kernel.py",
      "var = np.full(len(X), self.constant)", "var = np.ones(len(X))",
      (f"{GP}::test_predictions_are_scikit_learns_bit_for_bit_at_any_call_size",),
      "the GP's own posterior would start the variance from 1 instead of the fitted signal variance: "
      "its standard deviations, conservative limits and intervals would be wrong"),
    F("maximum-kind-takes-min", "inversion", "surrogate/maximum.py",
      "        return self._stack(coded).max(axis=0)\n", "        return self._stack(coded).min(axis=0)\n",
      (MAXK,), "the maximum kind would predict the smaller mechanism: limits far above the simulator's",
      fast=True),
    F("maximum-kind-no-bonferroni", "inversion", "surrogate/maximum.py",
      "        return 1.0 - (1.0 - float(level)) / len(self.components)\n", "        return float(level)\n",
      (MAXK,), "the maximum's intervals and conservative limits would cover less than their stated level"),
    F("refine-reoptimises-after-check", "inversion", "doe/refine.py",
      "reoptimise = self.L is None and len(self.train) >= REOPTIMISE_GROWTH * self.optimised_at",
      "reoptimise = True",
      (f"{REFINE}::test_components_reach_the_tolerance_off_the_grid_too",),
      "every round would refit the hyperparameters: the checked accuracy jumps with each new optimum"),
    F("oscillation-best-is-worst", "report", "doe/report/summary.py",
      "idxmin()", "idxmax()",
      (REPORT_OSC,), "the summary would name the worst simulated friction as the best"),
    # ----------------------------------- faults a fresh reading of the code suggests, each caught by
    # a test near the code, not only by a distant end-to-end or pinned test
    F("effort-gravity-hard-coded", "physics", "sim_backend/cable_lift_batch.py",
      'g = np.array([0.0, 0.0, -chunk[0][1]["gravity"]])', "g = np.array([0.0, 0.0, -9.81])",
      (f"{SIM}::test_balanced_vertical_move_costs_m_a_under_any_gravity",
       f"{SIM}::test_the_weight_cancels_at_the_start_under_any_gravity"),
      "the effort would subtract the Earth's weight whatever the model's gravity: a study of another "
      "gravity (or none) would report the balancer's tension as effort"),
    F("acceleration-phase-through-cruise", "physics", "sim_backend/cable_lift_batch.py",
      "else ([ta, tc, tm], [0, 1, 1, 2])", "else ([ta, tc, tm], [0, 0, 1, 2])",
      (f"{SIM}::test_a_cruise_that_drags_most_belongs_to_the_braking_phase",),
      "the cruise would count as accelerating: the maximum kind's two mechanisms would be split at "
      "the wrong time, and peak_effort_braking would miss the cruise's drag"),
    F("fingerprint-omits-model-version", "store", "sim_backend/model.py",
      'f"{self.name}:{self.version}:{self._engine_version()}', 'f"{self.name}:{self._engine_version()}',
      (f"{STALE}::test_the_model_version_enters_the_fingerprint",
       f"{STALE}::test_a_new_model_version_re_simulates_every_stored_run"),
      "runs stored before a model's responses were defined anew (its version bumped) would be "
      "tabulated as the new model's"),
    F("coef-interval-one-sided-quantile", "statistics", "surrogate/_tables.py",
      "q = stats.t.ppf(1.0 - alpha / 2.0, df)", "q = stats.t.ppf(1.0 - alpha, df)",
      (COEF_CI,), "the coefficients' 95 % intervals would be 90 % intervals (ci_low / ci_high, summary, report)"),
    F("coef-p-value-one-sided", "statistics", "surrogate/_tables.py",
      "p = 2.0 * stats.t.sf(np.abs(t), df)", "p = stats.t.sf(np.abs(t), df)",
      (COEF_CI,), "every coefficient's p-value would be halved: terms would look significant that are not "
      "(and reduce = true would keep them)"),
    F("gp-noise-nugget-times-std", "statistics", "surrogate/gp.py",
      "return self.model.nugget * float(np.ravel(self.posterior.y_std)[0]) ** 2",
      "return self.model.nugget * float(np.ravel(self.posterior.y_std)[0])",
      (f"{GP}::test_prediction_interval_adds_the_nugget_times_the_response_variance",
       f"{GP}::test_lower_conservative_limit_is_a_dense_scan_of_the_kriging_bound"),
      "a GP's prediction intervals and conservative limits would add nugget * y_std instead of the "
      "noise variance nugget * y_std²: wrong with any nugget but the default"),
    F("gp-signal-std-is-variance", "statistics", "surrogate/gp.py",
      '"signal_std": float(np.sqrt(np.exp(self.model.theta[0])) * y_std)',
      '"signal_std": float(np.exp(self.model.theta[0]) * y_std ** 2)',
      (f"{GP}::test_signal_std_is_the_prior_standard_deviation_far_from_every_run",),
      "the GP's signal standard deviation (summary, report, surrogate.json) would be its variance"),
    F("lower-bound-variance-not-mirrored", "inversion", "surrogate/_surface_inversion.py",
      "q = [qd * mirror**d for d, qd in enumerate(q)]", "q = list(q)",
      (LOWER,), "side = 'lower' with confidence would take the prediction variance at the mirror image "
      "of each point: the conservative limit would not be the bound's crossing"),
    F("scout-starts-not-polished", "gp", "surrogate/gp.py",
      "                                                 n_restarts_optimizer=starts,\n",
      "                                                 n_restarts_optimizer=0,\n",
      ("tests/surrogate/test_gp_hyperparameter_subset.py::"
       "test_starts_on_the_subsets_first_runs_find_the_optimum_of_every_start_on_the_subset",),
      "the optimiser's random starts would be skipped on the small subset: one start alone may miss the optimum"),
    F("limits-confirmed-either", "inversion", "doe/refine.py",
      "answers_agree(sn, vn, Ls, L, rf.tolerance) & (err <= rf.tolerance)",
      "answers_agree(sn, vn, Ls, L, rf.tolerance) | (err <= rf.tolerance)",
      (f"{LIMIT_TABLES}::test_confirmed_needs_both_the_tolerance_and_the_same_kind_of_answer",),
      "limits.csv would call a limit confirmed when only its status agrees (or only its error is small)"),
    F("range-end-agrees-at-any-distance", "inversion", "doe/refine.py",
      "& (relative_errors(value, truth) <= tolerance)) if len(a)", ") if len(a)",
      ("tests/refine/test_refine_steps.py::test_a_limit_at_the_ranges_end_and_the_whole_range_are_one_answer",),
      "'the whole range meets the target' would agree with a simulator limit far inside the range: "
      "verification would pass a surrogate that misses a limit"),
    F("refine-check-due-without-uncertainty", "inversion", "doe/refine.py",
      "due = _check_due(v, self.preds, g, rf.tolerance, _largest(unc_c, cand), full)",
      "due = _check_due(v, self.preds, g, rf.tolerance, 0.0, full)",
      ("tests/refine/test_refine_steps.py::test_after_the_check_the_next_run_goes_where_the_simulator_disagrees",),
      "the simulator would check a surrogate still unsure of itself, at the first round"),
    F("jumps-do-not-decide-the-verdict", "inversion", "surrogate/verification.py",
      """              and (jumps is None or jumps["ok"]))""", ")",
      ("tests/refine/test_limit_jumps.py::test_a_jump_the_surrogate_puts_a_little_early_leaves_the_limit_unverified",),
      "a limit off beside its jumps would still be called verified"),
    F("jumps-not-located", "inversion", "doe/limit_jumps.py",
      "    for _ in range(BISECTIONS):", "    for _ in range(0):",
      ("tests/refine/test_limit_jumps.py::test_every_jump_is_found_on_the_line_and_the_smooth_part_is_not_one",),
      "every steep lattice edge would count as a jump, at its midpoint, and the check's points would "
      "straddle the edge's middle, not the jump"),
    F("jumps-straddled-on-one-side", "inversion", "doe/limit_jumps.py",
      "        for side in (-1, 1):", "        for side in (1, 2):",
      ("tests/refine/test_limit_jumps.py::test_the_straddling_points_are_the_largest_jump_first_then_the_farthest_offset_either_side",),
      "both points of a jump would lie above it: a jump misplaced late would go unseen"),
    F("jump-probes-on-the-outer-branch", "inversion", "doe/refine.py",
      'inner = min(j.below, j.above) if an.side == "upper" else max(j.below, j.above)',
      'inner = max(j.below, j.above) if an.side == "upper" else min(j.below, j.above)',
      ("tests/refine/test_limit_jumps.py::test_after_the_check_a_failing_point_beside_a_jump_gets_runs_either_side_of_it_on_the_inner_branch",),
      "the runs beside a jump would go where the limit already is, not where the bump decides the jump"),
    F("limit-check-error-sign", "inversion", "doe/limits.py",
      'error=float(v) - truth["true_limit"]', 'error=truth["true_limit"] - float(v)',
      (f"{LIMIT_TABLES}::test_limit_check_error_is_the_surrogates_limit_minus_the_simulators",),
      "limit_check.csv's error would call an optimistic surrogate conservative"),
    F("set-twice-keeps-last", "store", "doe/cli_values.py",
      '        if name in out:\n            raise ArgumentError(f"--set gives {name!r} twice")\n'
      '        out[name] = parse_number',
      "        out[name] = parse_number",
      (SET_VALUES,), "doe simulate --set friction=10 --set friction=12 would simulate 12 without a word"),
    F("set-grid-twice-keeps-last", "store", "doe/cli_values.py",
      '        if name in out:\n            raise ArgumentError(f"--set gives {name!r} twice")\n'
      "        is_grid |=",
      "        is_grid |=",
      (SET_VALUES,), "doe limit --set mass=30 --set mass=40 would answer for 40 without a word"),
]


def _files(repo: Path) -> list[str]:
    try:
        out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
                             cwd=repo, check=True, capture_output=True).stdout
        return [p for p in out.decode().split("\0") if p and (repo / p).is_file()]
    except (OSError, subprocess.CalledProcessError):
        skip = {".git", "reports", "__pycache__", ".pytest_cache"}
        return [str(p.relative_to(repo)) for p in repo.rglob("*")
                if p.is_file() and not skip & set(p.relative_to(repo).parts)]


def copy_tree(dest: Path) -> Path:
    for rel in _files(REPO):
        target = dest / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / rel, target)
    return dest


def _env(tree: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree)
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    env.pop("PYTEST_ADDOPTS", None)
    return env


def run_tests(tree: Path, tests, timeout: float) -> tuple[str, float, str]:
    """Run ``tests`` in ``tree``: ('pass' | 'fail' | 'timeout' | 'error', seconds, tail of output)."""
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "--no-header", *tests]
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, cwd=tree, env=_env(tree), capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - t0, ""
    dt = time.perf_counter() - t0
    tail = "\n".join((p.stdout + p.stderr).strip().splitlines()[-15:])
    return {0: "pass", 1: "fail"}.get(p.returncode, "error"), dt, tail


def apply(tree: Path, fault: Fault) -> str | None:
    """Put ``fault`` into ``tree``; returns the original text, or None when the snippet is stale."""
    path = tree / fault.file
    if not path.is_file():
        return None
    text = path.read_text()
    if text.count(fault.find) != 1:
        return None
    path.write_text(text.replace(fault.find, fault.replace, 1))
    return text


def check(tree: Path, fault: Fault, timeout: float) -> tuple[str, float, str]:
    original = apply(tree, fault)
    if original is None:
        path = tree / fault.file
        n = path.read_text().count(fault.find) if path.is_file() else 0
        return "STALE", 0.0, f"snippet found {n} times in {fault.file} (must be exactly once)"
    try:
        outcome, dt, tail = run_tests(tree, fault.tests, timeout)
    finally:
        (tree / fault.file).write_text(original)
    verdict = {"fail": "caught", "timeout": "caught", "pass": "SURVIVED", "error": "ERROR"}[outcome]
    return verdict, dt, tail


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fast", action="store_true", help="only the CI subset")
    ap.add_argument("--only", nargs="+", metavar="ID", help="only these faults")
    ap.add_argument("--list", action="store_true", help="print the list of faults and exit")
    ap.add_argument("--stale", action="store_true",
                    help="only check that each snippet is in its file exactly once and each test exists; "
                         "runs no test")
    ap.add_argument("--jobs", type=int, default=1, help="faults checked at once, one tree copy each (default 1)")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds per fault before it counts as caught")
    ap.add_argument("--verbose", action="store_true", help="show the tests' output of survivors and errors")
    ap.add_argument("--skip-baseline", action="store_true",
                    help="do not first run the tests without faults (when the suite has just passed, as in "
                         "tools/test.sh)")
    args = ap.parse_args(argv)

    ids = [f.id for f in FAULTS]
    assert len(set(ids)) == len(ids), "duplicate fault ids"
    chosen = FAULTS
    if args.only:
        unknown = [i for i in args.only if i not in ids]
        if unknown:
            print(f"mutants: error: unknown fault {unknown[0]!r}; see --list", file=sys.stderr)
            return 2
        chosen = [f for f in FAULTS if f.id in args.only]
    elif args.fast:
        chosen = [f for f in FAULTS if f.fast]
    if args.list:
        for f in chosen:
            flags = ("fast " if f.fast else "") + ("core" if f.core else "")
            print(f"{f.id:38s} {f.area:10s} {f.file:28s} {flags}\n    {f.why}\n    tests: {' '.join(f.tests)}")
        print(f"{len(chosen)} faults ({sum(f.fast for f in chosen)} in --fast, "
              f"{sum(f.core for f in chosen)} in the core set)")
        return 0

    if args.stale:
        bad = 0
        for f in chosen:
            path = REPO / f.file
            n = path.read_text().count(f.find) if path.is_file() else 0
            missing = [t for t in f.tests if not (REPO / t.split("::")[0]).exists()]
            if n != 1 or missing:
                bad += 1
                why = f"snippet found {n} times in {f.file}" if n != 1 else f"no test {missing[0]}"
                print(f"STALE     {f.area:10s} {f.id:38s} {why}")
        print(f"{len(chosen) - bad} of {len(chosen)} faults apply, {bad} stale")
        return 0 if bad == 0 else 1

    t_start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="mutants-") as tmp:
        trees = [copy_tree(Path(tmp) / f"tree{j}") for j in range(max(1, args.jobs))]
        probe = subprocess.run([sys.executable, "-c", "import doe, sim_backend, surrogate; print(doe.__file__)"],
                               cwd=trees[0], env=_env(trees[0]), capture_output=True, text=True)
        if not probe.stdout.strip().startswith(str(trees[0])):
            print(f"mutants: error: the copy's packages are not the ones imported ({probe.stdout.strip()!r})",
                  file=sys.stderr)
            return 2
        union = sorted({t for f in chosen for t in f.tests})
        if not args.skip_baseline:
            outcome, dt, tail = run_tests(trees[0], union, args.timeout * 2)
            if outcome != "pass":
                print(f"mutants: error: the tests fail without any fault ({outcome}, {dt:.0f} s):\n{tail}",
                      file=sys.stderr)
                return 2
            print(f"baseline: {len(union)} test files pass on the unmodified copy ({dt:.1f} s)")

        free = list(trees)
        import threading

        lock = threading.Lock()

        def work(fault):
            with lock:
                tree = free.pop()
            try:
                return fault, *check(tree, fault, args.timeout)
            finally:
                with lock:
                    free.append(tree)

        results = []
        with ThreadPoolExecutor(max_workers=len(trees)) as pool:
            for fault, verdict, dt, tail in pool.map(work, chosen):
                results.append((fault, verdict))
                print(f"{verdict:9s} {fault.area:10s} {fault.id:38s} {dt:6.1f} s", flush=True)
                if verdict != "caught" and (args.verbose or verdict == "STALE"):
                    print("    " + tail.replace("\n", "\n    "))
    counts = {v: sum(1 for _, r in results if r == v) for v in ("caught", "SURVIVED", "STALE", "ERROR")}
    print(f"{counts['caught']} caught, {counts['SURVIVED']} survived, {counts['STALE']} stale, "
          f"{counts['ERROR']} errors of {len(results)} faults in {time.perf_counter() - t_start:.0f} s")
    for fault, verdict in results:
        if verdict != "caught":
            print(f"  {verdict}: {fault.id} ({fault.file}): {fault.why}")
    return 0 if counts["caught"] == len(results) else 1


if __name__ == "__main__":
    raise SystemExit(main())
