"""A chunk of cable-lift runs as one MuJoCo batch: the rollout, the robot's effort, its peaks and traces.

The robot's effort is the force it exerts on the payload,

    F(t) = m (a(t) - g) - T(t),

with ``m`` the payload mass, ``a`` its prescribed acceleration, ``g`` the
gravity vector and ``T`` the cable's force on the payload, computed for every
run of the chunk at once in per-thread work buffers. A run's peaks are read
per phase of its move (:func:`sim_backend.peaks.phase_peaks`): accelerating,
braking and after the stop. A run MuJoCo warned about, or whose state turned
non-finite, fails with the reason.
"""

from __future__ import annotations

import contextlib
import math
import threading
from typing import Any

import mujoco
import mujoco.batch
import numpy as np

from sim_backend import peaks
from sim_backend.backend import RunOutcome
from sim_backend.model import failed_outcome
from sim_backend.trajectory import TrapezoidalMove

RESPONSES = {
    "peak_effort": "N",
    "peak_effort_motion": "N",
    "peak_effort_after_stop": "N",
    "peak_effort_horizontal": "N",
    "peak_effort_accelerating": "N",
    "peak_effort_braking": "N",
}


#: columns of a trace, with units (documented in the README)
TRACE_COLUMNS = {
    "t": "s", "phi1": "rad", "phi2": "rad", "phi1_dot": "rad/s", "phi2_dot": "rad/s",
    "fx": "N", "fy": "N", "fz": "N",
    "payload_x": "m", "payload_y": "m", "payload_z": "m",
    "payload_ax": "m/s^2", "payload_ay": "m/s^2", "payload_az": "m/s^2",
    "tip_x": "m", "tip_y": "m", "tip_z": "m", "tension": "N",
}


_WARNINGS = sorted(
    (k.removeprefix("mjWARN_") for k, w in mujoco.mjtWarning.__members__.items() if k.startswith("mjWARN_")),
    key=lambda k: int(mujoco.mjtWarning.__members__["mjWARN_" + k]),
)


def _nsample(move: TrapezoidalMove, dt: float) -> int:
    """Samples of a run: t_k = k dt for k = 0..n-1 covering motion and dwell."""
    return int(math.floor(move.duration / dt + 1e-9)) + 1


_local = threading.local()


def _buffers(n: int, nstep: int) -> tuple[np.ndarray, np.ndarray]:
    """Two (n, nstep, 3) work arrays, kept per thread between calls.

    Fresh arrays of this size cost more in first-touch page faults than the
    arithmetic done in them; each thread (a Dask worker's, say) has its own.
    """
    size = n * nstep * 3
    held = getattr(_local, "buffers", None)
    if held is None or held[0].size < size:
        held = (np.empty(size), np.empty(size))
        _local.buffers = held
    return held[0][:size].reshape(n, nstep, 3), held[1][:size].reshape(n, nstep, 3)


@contextlib.contextmanager
def _quiet_mujoco():
    """Keep MuJoCo's warnings off the terminal: the batch's counters report them per run."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda _msg: None)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)


def failed_run(reason: str) -> RunOutcome:
    """The outcome of a run that failed for ``reason``: every response NaN."""
    return failed_outcome(RESPONSES, reason)


def simulate_chunk(model: mujoco.MjModel, chunk, nthread: int, traces: bool) -> list[RunOutcome]:
    """Simulate ``chunk``'s runs as one batch of ``model``; their outcomes in order.

    ``chunk`` holds ``(index, resolved parameters, move, initial joint angles)``
    per run; the runs share ``model`` (their structural parameters) and gravity.
    """
    dt = model.opt.timestep
    nsamples = [_nsample(m[2], dt) for m in chunk]
    t = np.arange(max(nsamples)) * dt
    batch, rec, control, acc = _rollout(model, chunk, t, nthread)
    warnings = np.asarray(batch.warning)
    force = _effort(chunk, rec, control, acc)
    out = []
    for r, (_, v, move, _q0) in enumerate(chunk):
        k = nsamples[r]
        warned = [w for w in range(warnings.shape[1]) if warnings[r, w, 1]]
        if warned:
            # a warned simulation stops stepping and repeats its last record
            moved = np.flatnonzero(np.any(rec[r, 1:] != rec[r, :-1], axis=1))
            t_stop = (moved[-1] + 1 if moved.size else 0) * dt
            what = ", ".join(f"{_WARNINGS[w]} (index {int(warnings[r, w, 0])})" for w in warned)
            err = batch.error(r)
            out.append(failed_run(
                f"MuJoCo warning {what} at t = {t_stop:.4f} s: the simulation is unstable "
                f"(try a smaller timestep){': ' + err if err else ''}"
            ))
            continue
        out.append(_outcome(move, t[:k], force[r, :k], rec[r, :k], dt, traces))
    return out


def _rollout(model, chunk, t, nthread):
    """The batch of ``chunk``'s runs rolled out over the times ``t``.

    Returns ``(batch, rec, control, acc)``: the batch (its warnings and errors),
    the recorded sensors (n, nstep, 11), and the payload's prescribed positions
    and accelerations (n, nstep, 3) in the thread's work buffers.
    """
    n, nstep = len(chunk), t.size
    batch = mujoco.batch.Batch(model, n, nthread=max(1, int(nthread)))
    frictionloss = batch.expand("dof_frictionloss")
    damping = batch.expand("dof_damping")
    biasprm = batch.expand("actuator_biasprm")
    control, acc = _buffers(n, nstep)
    for r, (_, v, move, _q0) in enumerate(chunk):
        frictionloss[r] = (v["friction1"], v["friction2"])
        damping[r] = (v["damping1"], v["damping2"])
        biasprm[r, 0, 0] = -v["payload_mass"] * v["gravity"]
        move.sample_into(t, control[r], acc[r])
    batch.reset()
    qpos = batch.bind("qpos")
    qpos[:] = [m[3] for m in chunk]
    with _quiet_mujoco():
        rec = batch.rollout(
            nstep, control=control, control_spec=mujoco.mjtState.mjSTATE_MOCAP_POS, record=("sensordata",)
        )["sensordata"]
    return batch, rec, control, acc


def _effort(chunk, rec, control, acc) -> np.ndarray:
    """The robot's force on the payload, (n, nstep, 3) [N], for every run of the chunk at once.

    ``F = m (a - g) - T (tip - grip) / |tip - grip|``, computed in the buffers
    already there (the grip is where the control put the payload): this
    arithmetic is the runner's only cost over a plain rollout. ``control`` and
    ``acc`` are overwritten.
    """
    masses = np.array([v["payload_mass"] for _, v, _, _ in chunk], dtype=float)
    g = np.array([0.0, 0.0, -chunk[0][1]["gravity"]])
    cable = np.subtract(rec[..., 4:7], control, out=control)
    pull = np.einsum("ntk,ntk->nt", cable, cable)
    np.sqrt(pull, out=pull)
    np.divide(rec[..., 10], pull, out=pull)  # actuatorfrc = -T
    acc -= g
    acc *= masses[:, None, None]
    cable *= pull[..., None]
    force = acc
    force += cable
    return force


def _outcome(move, t, f, s, dt, traces: bool) -> RunOutcome:
    """One run's outcome from its force ``f`` (k, 3) [N] and sensors ``s`` at the times ``t``: peaks, trace."""
    k = t.size
    mag = np.sqrt(np.einsum("tk,tk->t", f, f))
    if not np.isfinite(mag).all():  # any non-finite state reaches the force
        return failed_run("simulation diverged: non-finite state or force")
    ta, tm = move.accel_time, move.motion_time
    tc = tm - ta
    corners, pieces = ([ta, tm], [0, 1, 2]) if tc <= ta + peaks.EPS else ([ta, tc, tm], [0, 1, 1, 2])
    # the dwell's end falls between steps too: a swing still growing there is read at it
    cycle_end = tm + move.dwell if move.dwell > 0.0 else None
    accelerating, braking, after = peaks.phase_peaks(t, f, corners, pieces, end=cycle_end)
    if move.dwell <= 0.0:
        after = math.nan
    (horizontal,) = peaks.phase_peaks(t, f[:, :2], corners, [0] * len(pieces), end=cycle_end)
    motion = max(accelerating, braking)
    responses = {
        "peak_effort": motion if math.isnan(after) else max(motion, after),
        "peak_effort_motion": motion,
        "peak_effort_after_stop": after,
        "peak_effort_horizontal": horizontal,
        "peak_effort_accelerating": accelerating,
        "peak_effort_braking": braking,
    }
    extra: dict[str, Any] = {"stop_time": move.motion_time, "duration": (k - 1) * dt}
    if traces:
        extra["trace"] = _trace(move, t, f.copy(), s)  # the work buffers are reused by the next call
    return RunOutcome("done", responses, "", steps=k, extra=extra)


def _trace(move, t, f, s):
    """A run's time history, the columns of :data:`TRACE_COLUMNS`."""
    import pandas as pd

    pa = move.sample(t)[2]
    return pd.DataFrame(
        {
            "t": t, "phi1": s[:, 0], "phi2": s[:, 1], "phi1_dot": s[:, 2], "phi2_dot": s[:, 3],
            "fx": f[:, 0], "fy": f[:, 1], "fz": f[:, 2],
            "payload_x": s[:, 7], "payload_y": s[:, 8], "payload_z": s[:, 9],
            "payload_ax": pa[:, 0], "payload_ay": pa[:, 1], "payload_az": pa[:, 2],
            "tip_x": s[:, 4], "tip_y": s[:, 5], "tip_z": s[:, 6], "tension": -s[:, 10],
        }
    )
