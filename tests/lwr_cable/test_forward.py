"""cable_lift_lwr checked by forward simulation and by the energy balance.

* The LWR and the cable-lift HOBM in one MuJoCo model, the payload joined to the
  flange by a ``connect`` equality, driven by the model's torques (plus a weak PD,
  because the LWR is open-loop unstable under gravity), follows the planned path:
  the rigid, perfectly tracking robot the model assumes is checked, not assumed.
  Feeding the LWR-alone torques instead (a control experiment) leaves the PD to
  carry the HOBM: it must then work far harder and track far worse.
* Energy: the work of the joint torques over a cycle equals the change of the
  LWR's energy (MuJoCo's), the balancer's (tension x change of cable length), the
  HOBM's kinetic energy at the end, and the friction losses of the HOBM's joints.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim_backend import cable_lift, lwr
from sim_backend.cable_lift_lwr import CableLiftLwrBackend
from sim_backend.cable_lift_lwr_check import simulate_joined
from sim_backend.cable_lift_lwr_method import resolve

POINT = {"friction": 15.0, "payload_mass": 30.0, "acceleration": 1.5, "cruise_speed": 2.0, "dwell": 1.0,
         "timestep": 0.001}


def test_joined_forward_simulation_follows_the_path():
    fed = simulate_joined(POINT, bandwidth=20.0)
    # tolerance 3 mm on the flange over the 3.3 s cycle (measured 1.5 mm with a 1 ms step)
    assert fed.flange_error.max() < 3e-3
    assert fed.joint_gap.max() < 1e-3  # the connect constraint holds
    assert np.abs(fed.phi_error).max() < 5e-3  # the HOBM swings as in the cable-lift simulation [rad]
    # the PD only trims: its torque is small beside the feed-forward
    assert np.median(fed.feedback) < 0.01 * np.abs(fed.torque).max()
    alone = simulate_joined(POINT, bandwidth=20.0, feed_forward="tau_lwr")
    assert alone.flange_error.max() > 5 * fed.flange_error.max()
    assert np.median(alone.feedback) > 100 * np.median(fed.feedback)


def test_work_of_the_joint_torques_is_the_energy_change_plus_friction_losses():
    params = {**POINT, "friction": 20.0, "timestep": 0.002, "dwell": 2.0}
    v = resolve(params)
    o = CableLiftLwrBackend().simulate(params)
    tr = o.extra["trace"]
    t = tr["t"].to_numpy()
    theta = tr[[f"theta{i}" for i in range(1, 7)]].to_numpy()
    dtheta = tr[[f"theta{i}_dot" for i in range(1, 7)]].to_numpy()
    tau = tr[[f"tau{i}" for i in range(1, 7)]].to_numpy()
    power = np.einsum("ni,ni->n", tau, dtheta)
    work = np.trapezoid(power, t)
    gross = np.trapezoid(np.abs(power), t)

    # the LWR's own energy (MuJoCo's potential and kinetic), start and end
    m = lwr.load_lwr_model()
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    d = mujoco.MjData(m)

    def lwr_energy(k):
        d.qpos[:] = theta[k]
        d.qvel[:] = dtheta[k]
        mujoco.mj_forward(m, d)
        return d.energy.sum()

    d_lwr = lwr_energy(-1) - lwr_energy(0)
    # the ideal balancer stores tension x cable length (a counterweight); the payload starts and
    # ends at rest at the same height
    length = np.linalg.norm(tr[["tip_x", "tip_y", "tip_z"]].to_numpy()
                            - tr[["payload_x", "payload_y", "payload_z"]].to_numpy(), axis=1)
    d_balancer = v["payload_mass"] * v["gravity"] * (length[-1] - length[0])
    # the HOBM's links still swing at the end: their kinetic energy (MuJoCo's, from the trace)
    mh = cable_lift.build_spec(v).compile()
    mh.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    dh = mujoco.MjData(mh)
    dh.qpos[:] = tr[["phi1", "phi2"]].to_numpy()[-1]
    dh.qvel[:] = tr[["phi1_dot", "phi2_dot"]].to_numpy()[-1]
    mujoco.mj_forward(mh, dh)
    ke_hobm = dh.energy[1]
    # dry friction: the joint's torque is the friction torque while it slides
    rates = np.abs(tr[["phi1_dot", "phi2_dot"]].to_numpy())
    losses = np.trapezoid(v["friction1"] * rates[:, 0] + v["friction2"] * rates[:, 1], t)
    balance = d_lwr + d_balancer + ke_hobm + losses
    assert losses > 0.1 * gross  # the check is not dominated by the LWR's own terms
    # tolerance 0.5 % of the gross energy flow (measured 0.11 %: the 2 ms step, the friction constraint's creep)
    assert abs(work - balance) < 0.005 * gross, (work, balance, gross)
    # with the force's sign flipped (tau_lm - J^T F) the balance fails by far
    tau_lm = tr[[f"tau{i}_lwr" for i in range(1, 7)]].to_numpy()
    wrong = np.trapezoid(np.einsum("ni,ni->n", 2 * tau_lm - tau, dtheta), t)
    assert abs(wrong - balance) > 0.2 * gross


def test_exported_mjcf_loads_with_the_payload_at_the_flange(tmp_path):
    path = CableLiftLwrBackend().export_mjcf({"payload_mass": 25.0, "friction": 30.0}, tmp_path / "joined.xml")
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("start").id)
    mujoco.mj_forward(m, d)
    flange, grip, tip = (d.site_xpos[m.site(n).id] for n in ("lwr/flange", "grip", "tip"))
    # MJCF text rounds the LWR's frames to MuJoCo's printed precision: ~1 um at the flange
    assert np.linalg.norm(flange - grip) < 1e-5
    assert np.allclose(grip, [1.3, 1.2, 1.0], atol=1e-5)  # the path's start
    assert np.allclose(tip[:2], grip[:2], atol=1e-5)  # the cable hangs straight
    assert m.body("payload").mass == 25.0 and m.dof_frictionloss[m.joint("phi1").dofadr[0]] == 30.0
    assert m.actuator_biasprm[m.actuator("balancer").id][0] == pytest.approx(-25.0 * 9.81)
