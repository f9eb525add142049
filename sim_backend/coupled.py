"""The coupled rigid HOBM + LWR as a study model (``coupled_lwr``): its runs, peaks and traces.

A run is the §4 inverse dynamics (:mod:`sim_backend.coupled_method`) along the
trajectory; its responses are the torques' and the HOBM force's peaks, read
between the ramp's corners, and the smallest HOBM margin. The model's MJCF
export is the closed chain of :mod:`sim_backend.coupled_check`.
Units: SI throughout (m, rad, s, kg, N, N*m).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import mujoco
import numpy as np

from sim_backend import lwr, peaks
from sim_backend.backend import RunOutcome
from sim_backend.coupled_check import closed_chain_mjcf
from sim_backend.coupled_method import (HOBM_L1, HOBM_L2, HOBM_XML, PARAMETERS, CoupledResult, coupled_torques,
                                        hobm_base, hobm_z_range, lwr_path, resolve)
from sim_backend.errors import ParameterError, TrajectoryError
from sim_backend.model import AnalysisDefaults, Model, Prepared, ReportSection, failed_outcome

VERSION = "2"

#: bytes the trajectory holds per sample: joint angles, rates, accelerations, Jacobians,
#: HOBM joints, forces and both torque sets (a generous bound, for refusing impossible runs)
BYTES_PER_SAMPLE = 128 * 8


RESPONSES: dict[str, str] = {
    **{f"peak_tau{i}": "N*m" for i in range(1, 7)},
    **{f"peak_tau{i}_hobm": "N*m" for i in range(1, 7)},
    "peak_tau_max_hobm": "N*m",
    "peak_force_hobm": "N",
    "min_hobm_margin": "-",
}


def torques_frame(result: CoupledResult):
    """``torques.csv``'s table: columns t [s], tau1..tau6, tau1_hobm..tau6_hobm [N*m]."""
    import pandas as pd

    cols = {"t": result.t}
    cols.update({f"tau{i + 1}": result.tau_lm[:, i] for i in range(6)})
    cols.update({f"tau{i + 1}_hobm": result.tau[:, i] for i in range(6)})
    return pd.DataFrame(cols)


#: how far beside a corner of the blended ramp its one-sided values are taken [s]
CORNER_OFFSET = 1e-9


def corner_result(v: Mapping[str, Any]) -> CoupledResult:
    """The run at both sides of each corner of the ramp, where the acceleration jumps.

    The torques jump with the acceleration and often peak right at a corner, which
    the sample grid misses by up to a sample's worth of their slope; these four
    points give the peak read-out the values at the corners themselves.
    """
    tau, tf = v["tau_blend"], v["t_final"]
    t = [tau - CORNER_OFFSET, tau + CORNER_OFFSET, tf - tau - CORNER_OFFSET, tf - tau + CORNER_OFFSET]
    return coupled_torques(v, t=np.clip(t, 0.0, tf))


def responses_of(result: CoupledResult, corners: CoupledResult | None = None) -> dict[str, float]:
    """Peak responses of one run (see :data:`RESPONSES`).

    With ``corners`` (:func:`corner_result` of the same parameters) each peak is read
    from the smooth pieces between the ramp's corners (:func:`sim_backend.peaks.phase_peaks`):
    the corner values themselves, and a peak between samples located by a parabola, so
    the peaks move smoothly with the motion time instead of with where the samples fall.
    """
    if corners is None:
        t, order, bounds, pieces = result.t, slice(None), [], [0]
    else:
        # samples much nearer a corner than their spacing are left out: the corner's own
        # values stand there, and nodes a nanosecond apart would make the parabolas ill-posed
        gap = 0.25 * float(np.diff(result.t).min()) if result.t.size > 1 else 0.0
        near = np.abs(result.t[:, None] - corners.t[None, :]).min(axis=1) < gap
        keep = np.concatenate([np.flatnonzero(~near), result.t.size + np.arange(corners.t.size)])
        t = np.concatenate([result.t, corners.t])[keep]
        order = keep[np.argsort(t, kind="stable")]
        t = np.concatenate([result.t, corners.t])[order]
        bounds = [float(corners.t[0] + CORNER_OFFSET), float(corners.t[2] + CORNER_OFFSET)]
        pieces = [0, 0, 0]

    def series(name: str) -> np.ndarray:
        values = getattr(result, name)
        return values if corners is None else np.concatenate([values, getattr(corners, name)])[order]

    # every joint's torque, without and with the HOBM, as scalar columns read in one pass
    joints = peaks.column_peaks(t, np.hstack([series("tau_lm"), series("tau")]), bounds, pieces)[0]
    out = {f"peak_tau{i + 1}": float(joints[i]) for i in range(6)}
    out.update({f"peak_tau{i + 1}_hobm": float(joints[6 + i]) for i in range(6)})
    out["peak_tau_max_hobm"] = max(out[f"peak_tau{i}_hobm"] for i in range(1, 7))
    out["peak_force_hobm"] = float(peaks.phase_peaks(t, series("force_hobm"), bounds, pieces)[0])
    out["min_hobm_margin"] = float(result.margin.min())
    return out


def trace_frame(result: CoupledResult):
    """A run's time history (``doe simulate --trace``, ``traces/``), one row per sample.

    Columns: ``t`` [s]; ``theta1``..``theta6`` [rad] (LWR joints); ``tau1``..``tau6``
    [N*m] (LWR torques without the HOBM, ``tau_lm``); ``tau1_hobm``..``tau6_hobm``
    [N*m] (with it, ``tau``); ``force_hobm_x/y/z`` [N] (``F_H``, the force the robot
    applies to the HOBM at the payload point); ``hobm_margin`` [-] (``|sin phi2|``).
    """
    frame = torques_frame(result)
    for i in range(6):
        frame[f"theta{i + 1}"] = result.theta[:, i]
    for k, axis in enumerate("xyz"):
        frame[f"force_hobm_{axis}"] = result.force_hobm[:, k]
    frame["hobm_margin"] = result.margin
    order = ["t", *(f"theta{i}" for i in range(1, 7)), *(c for c in frame.columns if c.startswith("tau")),
             "force_hobm_x", "force_hobm_y", "force_hobm_z", "hobm_margin"]
    return frame[order]


class CoupledBackend(Model):
    """The coupled rigid HOBM + LWR as a DOE model (study model ``coupled_lwr``).

    A run is the §4 inverse dynamics along the trajectory, from MuJoCo's quantities
    identified once per model (:mod:`sim_backend.coupled_dynamics`). Responses [N*m]: ``peak_tau{i}`` = max |tau_i|
    without the HOBM, ``peak_tau{i}_hobm`` with it, ``peak_tau_max_hobm`` the
    largest of those; ``peak_force_hobm`` [N] the largest |F_H|; ``min_hobm_margin``
    [-] the smallest |sin phi2|. A point whose path leaves the HOBM's workspace or
    nears its singularity fails with the reason. Its trace is :func:`trace_frame`;
    its MJCF export is the closed chain (:func:`sim_backend.coupled_check.closed_chain_spec`) with keyframe
    ``start`` on the trajectory.
    """

    name = "coupled_lwr"
    readmes = ("models/lwr6/README.md", "models/telescopic_hobm/README.md")
    version = VERSION
    parameters = PARAMETERS
    responses = RESPONSES
    labels = {
        **{f"peak_tau{i}": f"peak LWR torque τ{i} without the HOBM" for i in range(1, 7)},
        **{f"peak_tau{i}_hobm": f"peak LWR torque τ{i} with the HOBM" for i in range(1, 7)},
        "peak_tau_max_hobm": "peak LWR joint torque with the HOBM",
        "peak_force_hobm": "peak HOBM force on the LWR",
        "min_hobm_margin": "smallest HOBM margin |sin φ2|",
        "t_final": "motion time", "hobm_base_dx": "HOBM column offset", "payload_mass": "payload mass",
    }
    sources = (lwr.LWR_XML, HOBM_XML)
    capabilities = frozenset({"simulate", "trace", "export_mjcf", "task", "nominal_outputs"})
    #: the shortest motion time keeping every LWR joint torque at or below
    #: 150 N*m with the HOBM (torques fall as the move slows: side "lower"),
    #: the HOBM column offset tuned
    analysis_defaults = AnalysisDefaults(target=150.0, solve="t_final", side="lower",
                                         tune="hobm_base_dx", response="peak_tau_max_hobm")
    #: the largest joint torque is exactly the largest of the joints' peaks (responses_of):
    #: each joint's peak is smooth where the largest has a ridge (two joints trading places)
    maxima = {"peak_tau_max_hobm": tuple(f"peak_tau{i}_hobm" for i in range(1, 7))}
    #: the paper's Fig. 9 from torques.csv
    report_sections = (ReportSection("coupled_torques"),)

    # ------------------------------------------------------------------ hooks
    def _engine_version(self) -> str:
        return mujoco.__version__

    def _resolve(self, values: Mapping[str, Any], source: str) -> dict[str, Any]:
        return resolve(values, source)

    def _run_bytes(self, v: Mapping[str, Any]) -> tuple[float, str, str]:
        samples = v["t_final"] / v["sample_dt"] + 1.0
        why = f"{samples:.3g} samples of {v['sample_dt']:g} s over {v['t_final']:g} s"
        return samples * BYTES_PER_SAMPLE, "sample_dt", why

    def _check(self, resolved: Mapping[str, Any]) -> None:
        coupled_torques(resolved)  # the nominal path must be feasible

    def _task(self, v: Mapping[str, Any]) -> dict:
        t, xyz = lwr_path(v)
        return {
            "hobm": {
                "base": hobm_base(v),
                "l1": HOBM_L1,
                "l2": HOBM_L2,
                "elbow": v["hobm_elbow"],
                "z_range": hobm_z_range(v),
            },
            "lwr": {"base": (0.0, 0.0, 0.0), "yaw": 0.0},
            "path": {"t": t, "xyz": xyz},
        }

    def _mjcf(self, v: Mapping[str, Any]) -> str:
        return closed_chain_mjcf(v)

    def _nominal_outputs(self, v: Mapping[str, Any], folder: Path) -> list[Path]:
        """``torques.csv`` (at the fixed parameters) and ``lwr.xml``."""
        csv = folder / "torques.csv"
        torques_frame(coupled_torques(v)).to_csv(csv, index=False, float_format="%.10g")
        xml = folder / "lwr.xml"
        xml.write_text(lwr.LWR_XML.read_text())
        return [csv, xml]

    # ------------------------------------------------------------------ runs
    def run_batch(
        self,
        prepared: Prepared,
        points: Sequence[Mapping[str, float]],
        nthread: int = 1,
        traces: bool = False,
    ) -> list[RunOutcome]:
        """Evaluate each point (overrides of the fixed parameters); outcomes in order.

        A point is mostly Python-level numpy work (the method's structured
        evaluation, :mod:`sim_backend.coupled_dynamics`), so large batches are split
        over ``nthread`` joblib worker processes, where threads would share one
        interpreter lock; small ones
        stay in-process (a worker costs more to start than they take). Each
        point's numbers are the same either way. With ``traces`` each outcome
        carries the :func:`trace_frame` table.
        """
        nproc = max(1, int(nthread))
        if nproc > 1 and len(points) >= PARALLEL_MIN_POINTS:
            from joblib import Parallel, delayed

            index = list(range(len(points)))
            done = Parallel(n_jobs=nproc, backend="loky")(
                delayed(_evaluate)(prepared, points[i::nproc], traces, index[i::nproc]) for i in range(nproc)
            )
            outcomes: list[RunOutcome] = [None] * len(points)  # type: ignore[list-item]
            for i, part in enumerate(done):
                outcomes[i::nproc] = part
            return outcomes
        return _evaluate(prepared, points, traces)


#: batches at least this large are spread over worker processes: a round of the limit check's
#: root-finding (one run per check point) is this large, and the workers persist between rounds
PARALLEL_MIN_POINTS = 8


def _evaluate(prepared: Prepared, points: Sequence[Mapping[str, float]], traces: bool,
              index: Sequence[int] | None = None) -> list[RunOutcome]:
    """The points one after another, in this process (see CoupledBackend.run_batch).

    ``index`` numbers the points in the caller's batch, for the messages.
    """
    outcomes = []
    for i, point in zip(index if index is not None else range(len(points)), points):
        try:
            v = resolve({**prepared.fixed, **point}, f"run {i}")
            result = coupled_torques(v)
            corners = corner_result(v)
        except (ParameterError, TrajectoryError) as exc:
            outcomes.append(failed_outcome(RESPONSES, str(exc)))
            continue
        extra = {"trace": trace_frame(result)} if traces else {}
        outcomes.append(RunOutcome("done", responses_of(result, corners), "", int(result.t.size), extra))
    return outcomes
