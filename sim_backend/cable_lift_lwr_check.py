"""cable_lift_lwr's forward check: the LWR and the cable-lift HOBM joined in one model, driven by the torques.

:mod:`sim_backend.cable_lift_lwr_method` computes the torques of a rigid robot that
tracks its path exactly. Here the joined model (:func:`sim_backend.cable_lift_lwr.joined_spec`:
the payload a free body held at the flange by a ball joint) is simulated forward, the
LWR driven by those torques plus a tracking feedback of a stated bandwidth, so that
the assumption is checked instead of made (tests/lwr_cable/test_forward.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import mujoco
import numpy as np

from sim_backend import cable_lift, lwr
from sim_backend.cable_lift_lwr import LWR_PREFIX, CableLiftLwrBackend, joined_spec, start_qpos
from sim_backend.cable_lift_lwr_method import resolve
from sim_backend.errors import TrajectoryError


@dataclass(frozen=True)
class JoinedCheck:
    """Forward simulation of the joined LWR + HOBM driven by the model's torques.

    Attributes
    ----------
    t : ndarray (n,)
        Sample times [s].
    flange_error : ndarray (n,)
        Distance of the simulated flange from the planned payload path [m].
    joint_gap : ndarray (n,)
        Distance between the flange and the payload's grip (constraint violation) [m].
    phi_error : ndarray (n, 2)
        Simulated minus cable-lift HOBM joint angles [rad].
    feedback : ndarray (n,)
        Largest |PD torque| over the six joints [N*m].
    torque : ndarray (n, 6)
        The model's feed-forward torques ``tau`` [N*m].
    """

    t: np.ndarray
    flange_error: np.ndarray
    joint_gap: np.ndarray
    phi_error: np.ndarray
    feedback: np.ndarray
    torque: np.ndarray


def simulate_joined(params: Mapping[str, Any] | None = None, bandwidth: float = 20.0,
                    feed_forward: str = "tau", integrator: str = "implicitfast",
                    solref: float | None = None, solimp=None, payload_share: float = 1.0) -> JoinedCheck:
    """Forward-simulate the joined model (:func:`joined_spec`) with the model's torques.

    Each step the LWR's motors get the run's ``tau(t_k)`` (``feed_forward="tau"``;
    ``"tau_lwr"`` feeds the LWR-alone torques, a control experiment) plus a weak
    joint PD ``w^2 M_d (theta_plan - theta) + 2 w M_d (theta'_plan - theta')``, with
    ``M_d`` the diagonal of the LWR's inertia with the payload reflected at the
    start. The PD is there because the LWR is open-loop unstable under gravity
    (see docs/coupled.md): without it round-off alone would grow. The same time step
    and integrator as the cable-lift run; the weld's time constant is two steps.
    """
    v = resolve(params or {})
    run = CableLiftLwrBackend().simulate(dict(params or {}))
    if run.status != "done":
        raise TrajectoryError(run.reason)
    tr = run.extra["trace"]
    t = tr["t"].to_numpy()
    theta = tr[[f"theta{i}" for i in range(1, 7)]].to_numpy()
    dtheta = tr[[f"theta{i}_dot" for i in range(1, 7)]].to_numpy()
    ff = tr[[f"tau{i}{'_lwr' if feed_forward == 'tau_lwr' else ''}" for i in range(1, 7)]].to_numpy()
    spec = joined_spec(v)
    spec.equality("flange_payload").solref = [solref or 2.0 * v["timestep"], 1.0]
    if solimp is not None:
        spec.equality("flange_payload").solimp = list(solimp)
    spec.option.integrator = getattr(mujoco.mjtIntegrator, "mjINT_" + integrator.upper())
    m = spec.compile()
    d = mujoco.MjData(m)
    lq = np.array([m.joint(LWR_PREFIX + j).qposadr[0] for j in lwr.JOINTS])
    lv = np.array([m.joint(LWR_PREFIX + j).dofadr[0] for j in lwr.JOINTS])
    hq = np.array([m.joint(j).qposadr[0] for j in ("phi1", "phi2")])
    flange = m.site(LWR_PREFIX + lwr.FLANGE_SITE).id
    grip = m.site("grip").id
    motors = np.array([m.actuator("motor" + j.removeprefix("joint")).id for j in lwr.JOINTS])
    d.qpos[:] = start_qpos(m, v, theta[0])
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    jp = np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jp, None, flange)
    jl = jp[:, lv]
    md = np.diag(full[np.ix_(lv, lv)] + payload_share * v["payload_mass"] * jl.T @ jl)
    kp, kd = bandwidth**2 * md, 2.0 * bandwidth * md
    planned = cable_lift.move_of(v).sample(t)[0]
    phi_sim = tr[["phi1", "phi2"]].to_numpy()
    n = t.size
    ferr, gap, fb = np.empty(n), np.empty(n), np.zeros(n)
    perr = np.empty((n, 2))
    for k in range(n):
        ferr[k] = np.linalg.norm(d.site_xpos[flange] - planned[k])
        gap[k] = np.linalg.norm(d.site_xpos[flange] - d.site_xpos[grip])
        perr[k] = d.qpos[hq] - phi_sim[k]
        if k == n - 1:
            break
        pd = kp * (theta[k] - d.qpos[lq]) + kd * (dtheta[k] - d.qvel[lv])
        fb[k] = np.abs(pd).max()
        d.ctrl[motors] = ff[k] + pd
        mujoco.mj_step(m, d)
        if not np.all(np.isfinite(d.qpos)):
            raise FloatingPointError(f"joined simulation diverged at t = {t[k]:.4f} s")
    return JoinedCheck(t, ferr, gap, perr, fb, ff)
