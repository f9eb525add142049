"""cable_lift_lwr's joint torques and joint path held to outside truths.

* Pinocchio (an independent rigid-body dynamics library, built here from the DH
  table of Table 2 and the masses of Table 3, not from the project's MJCF) gives
  ``tau = RNEA(theta, theta', theta'') + J^T F`` on the model's own trajectory and
  force trace: the model's torques must agree to 1e-8 relative.
* Pinocchio's forward kinematics of the model's joint path must put the flange on
  the straight payload path at every sample, with the orientation rule of the
  workspace analysis (start orientation turned about z with the azimuth).
* The joint rates and accelerations must be the time derivatives of the joint
  angles (finite differences of the trace).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from sim_backend import cable_lift, lwr
from sim_backend.cable_lift_lwr import CableLiftLwrBackend
from sim_backend.cable_lift_lwr_method import resolve
from sim_backend.registry import get_backend

#: the runs checked: (friction [N*m], payload mass [kg], acceleration [m/s^2]); short dwell keeps them fast
RUNS = [(15.0, 30.0, 1.0), (45.0, 40.0, 2.0), (30.0, 20.0, 0.6)]
DWELL = 0.6


def _table2_pinocchio(base, yaw):
    """The LWR of Tables 2-3 in Pinocchio, base at ``base`` turned by ``yaw``; flange frame id."""
    model = pin.Model()
    # DH frame i = frame i-1 . Rz(theta_i) . Tz(d_i) Tx(a_i) Rx(alpha_i): joint i turns about z of frame i-1
    placement = pin.SE3(pin.utils.rotate("z", yaw), np.asarray(base, dtype=float))
    parent = 0
    for i in range(6):
        a, d, alpha = lwr.DH[i]
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        # Table 3 in the joint frame C_i (x_C = y, y_C = -x of the turned frame i-1, z_C = the axis):
        # a point (x, y, z) in C_i is (-y, x, z) in the turned frame; principal moments I_x, I_y, I_z
        # about the turned frame's axes
        x, y, z = lwr.COM_C[i]
        inertia = pin.Inertia(float(lwr.MASS[i]), np.array([-y, x, z]), np.diag(lwr.INERTIA[i]))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        placement = pin.SE3(np.eye(3), np.array([0.0, 0.0, d])) * pin.SE3(pin.utils.rotate("x", alpha),
                                                                           np.array([a, 0.0, 0.0]))
        parent = jid
    fid = model.addFrame(pin.Frame("flange", parent, 0, placement, pin.FrameType.OP_FRAME))
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    return model, fid


@pytest.fixture(scope="module")
def runs():
    backend = CableLiftLwrBackend()
    out = []
    for friction, mass, acc in RUNS:
        params = {"friction": friction, "payload_mass": mass, "acceleration": acc,
                  "cruise_speed": 2.0, "dwell": DWELL}
        o = backend.simulate(params)
        assert o.status == "done", o.reason
        out.append((params, o))
    return out


def test_torques_agree_with_pinocchio_rnea_plus_jacobian_transpose_force(runs):
    for params, o in runs:
        v = resolve(params)
        model, fid = _table2_pinocchio(v["lwr_base"], v["lwr_yaw"])
        data = model.createData()
        tr = o.extra["trace"]
        q = tr[[f"theta{i}" for i in range(1, 7)]].to_numpy()
        qd = tr[[f"theta{i}_dot" for i in range(1, 7)]].to_numpy()
        qdd = tr[[f"theta{i}_ddot" for i in range(1, 7)]].to_numpy()
        force = tr[["fx", "fy", "fz"]].to_numpy()
        tau = tr[[f"tau{i}" for i in range(1, 7)]].to_numpy()
        tau_lm = tr[[f"tau{i}_lwr" for i in range(1, 7)]].to_numpy()
        ref = np.empty_like(tau)
        ref_lm = np.empty_like(tau)
        for k in range(len(tr)):
            ref_lm[k] = pin.rnea(model, data, q[k], qd[k], qdd[k])
            jac = pin.computeFrameJacobian(model, data, q[k], fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            ref[k] = ref_lm[k] + jac[:3].T @ force[k]
        scale = np.abs(ref).max(axis=0)
        # joints 1-5 relative to their own peak; joint 6 carries ~0 (the flange point is on its axis)
        rel = np.abs(tau - ref).max(axis=0) / np.maximum(scale, 1.0)
        assert rel.max() < 1e-8, (params, rel)
        rel_lm = np.abs(tau_lm - ref_lm).max(axis=0) / np.maximum(np.abs(ref_lm).max(axis=0), 1.0)
        assert rel_lm.max() < 1e-8, (params, rel_lm)
        # the HOBM term matters: without J^T F the torques would be far off
        assert np.abs(ref - ref_lm).max() > 10.0
        # the responses are the trace's peaks over the ratings
        rated = np.asarray(v["rated_torque"])
        util = np.abs(ref) / rated
        assert o.responses["peak_torque_utilisation"] == pytest.approx(util.max(), rel=1e-8)
        j, k = np.unravel_index(np.argmax(util.T), util.T.shape)
        assert o.responses["limiting_joint"] == j + 1


def test_forward_kinematics_of_the_joint_path_is_the_payload_path(runs):
    for params, o in runs:
        v = resolve(params)
        model, fid = _table2_pinocchio(v["lwr_base"], v["lwr_yaw"])
        data = model.createData()
        tr = o.extra["trace"]
        q = tr[[f"theta{i}" for i in range(1, 7)]].to_numpy()
        move = cable_lift.move_of(v)
        planned = move.sample(tr["t"].to_numpy())[0]
        pos = np.empty_like(planned)
        rot = np.empty((len(tr), 3, 3))
        for k in range(len(tr)):
            pin.framesForwardKinematics(model, data, q[k])
            pos[k] = data.oMf[fid].translation
            rot[k] = data.oMf[fid].rotation
        assert np.abs(pos - planned).max() < 1e-9  # [m]
        # the payload's own recorded positions (the cable-lift simulation's mocap) agree too
        assert np.abs(pos - tr[["payload_x", "payload_y", "payload_z"]].to_numpy()).max() < 1e-9
        # orientation: the start orientation turned about the vertical with the azimuth seen from the base
        rel = planned - np.asarray(v["lwr_base"])
        psi = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
        for k in range(0, len(tr), 25):
            c, s = math.cos(psi[k] - psi[0]), math.sin(psi[k] - psi[0])
            rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            assert np.abs(rot[k] - rz @ rot[0]).max() < 1e-9
        # one branch: no joint jumps between samples
        assert np.abs(np.diff(q, axis=0)).max() < 0.05


def test_rates_and_accelerations_are_the_derivatives_of_the_joint_path(runs):
    params, o = runs[1]
    tr = o.extra["trace"]
    t = tr["t"].to_numpy()
    q = tr[[f"theta{i}" for i in range(1, 7)]].to_numpy()
    qd = tr[[f"theta{i}_dot" for i in range(1, 7)]].to_numpy()
    qdd = tr[[f"theta{i}_ddot" for i in range(1, 7)]].to_numpy()
    dt = t[1] - t[0]
    fd = (q[2:] - q[:-2]) / (2 * dt)
    # central differences are exact to O(dt^2 q''') away from the profile's corners
    move = cable_lift.move_of(resolve(params))
    corners = np.array([0.0, move.accel_time, move.motion_time - move.accel_time, move.motion_time])
    smooth = np.min(np.abs(t[1:-1, None] - corners[None, :]), axis=1) > 2 * dt
    assert np.abs(fd - qd[1:-1])[smooth].max() < 1e-4 * np.abs(qd).max()
    fdd = (qd[2:] - qd[:-2]) / (2 * dt)
    assert np.abs(fdd - qdd[1:-1])[smooth].max() < 1e-3 * np.abs(qdd).max()


def test_registered_and_declares_its_maximum():
    b = get_backend("cable_lift_lwr")
    assert isinstance(b, CableLiftLwrBackend)
    comps = b.maxima["peak_torque_utilisation"]
    assert len(comps) == 18 and all(c in b.responses for c in comps)
    assert b.analysis_defaults.target == 1.0 and b.analysis_defaults.solve == "acceleration"
    # ratings in SI: the UR10's 120 and 180 deg/s as rad/s
    assert b.parameters["rated_speed"].default == pytest.approx(
        [2.0943951, 2.0943951, 3.1415927, 3.1415927, 3.1415927, 3.1415927], rel=1e-7)
    assert b.parameters["rated_torque"].default == [330.0, 330.0, 150.0, 56.0, 56.0, 56.0]


def test_peak_utilisation_is_the_maximum_of_its_components(runs):
    b = CableLiftLwrBackend()
    for _, o in runs:
        r = o.responses
        comps = [r[c] for c in b.maxima["peak_torque_utilisation"]]
        assert r["peak_torque_utilisation"] == max(comps)
        joint, phase = int(r["limiting_joint"]), int(r["limiting_phase"])
        phase_name = ("accelerating", "braking", "after_stop")[phase - 1]
        assert r[f"torque_utilisation{joint}_{phase_name}"] == r["peak_torque_utilisation"]
        assert r["peak_effort"] == max(r[c] for c in b.maxima["peak_effort"])
