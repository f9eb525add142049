"""The robot models' physics across their documented domains (Hypothesis draws the points).

``coupled_lwr`` (the paper's Fig. 9: the LWR on a joint-space move, loaded by the rigid,
balanced HOBM through tau = tau_lm + J^T F_HOBM) and ``cable_lift_lwr`` (the LWR carrying
the swinging cable-lift HOBM's payload). Each property is a law of the equations:

* power balance (coupled_lwr): sum tau . theta' is the time derivative of the LWR's kinetic
  and potential energy plus the HOBM's kinetic energy (its weight is balanced), with the
  energies computed here from MuJoCo's mass matrix and the bodies' heights;
* homogeneity (coupled_lwr): the HOBM's part tau - tau_lm is linear in its masses and
  inertias together with the payload's, so scaling them all by lambda scales it by lambda;
  and it is affine in the payload mass alone;
* time scaling (coupled_lwr): the same joint path run c times slower (t_final and the blend
  times c) has rates / c and accelerations / c^2; the balanced HOBM's part is purely
  inertial, so tau - tau_lm at time c t is 1 / c^2 of its value at t, and tau_lm minus the
  static gravity torques scales the same way;
* virtual work (cable_lift_lwr): the HOBM term J^T F does the robot's work on the payload,
  (tau - tau_lm) . theta' = F . v, with v the closed-form trapezoid's velocity;
* ratings (cable_lift_lwr): utilisation is |tau| / rating, so scaling every rating by lambda
  scales every torque utilisation by 1 / lambda and leaves the limiting joint;
* convergence (cable_lift_lwr): halving the time step twice, the peak torque utilisation
  changes by less than 0.5 %, and by less than 0.1 % between the two finest steps.

The draws are few and derandomised; the coupled model is pure kinematics and inverse
dynamics (no integration) and the cable-lift runs are short, so the file costs seconds.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from sim_backend import cable_lift, lwr
from sim_backend import coupled_method as coupled
from sim_backend.cable_lift_lwr import CableLiftLwrBackend
from sim_backend.cable_lift_lwr_method import resolve
from sim_backend.errors import ParameterError, TrajectoryError
from mj_energy import energy

SETTINGS = settings(max_examples=8, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])
DEG = math.pi / 180.0

# coupled_lwr's documented domain (coupled.PARAMETERS), cut to moves its HOBM can follow
payload = st.floats(0.0, 60.0)
mass_scale = st.floats(0.2, 3.0)
t_final = st.floats(1.0, 4.0)
blend_share = st.floats(0.02, 0.4)  # tau_blend / t_final (< 1/2)
swing = st.floats(10.0, 50.0)       # theta1 moves from -swing to +swing [deg]


def _coupled_params(payload_mass, scale, tf, share, sw) -> dict:
    return {"payload_mass": payload_mass, "hobm_mass_scale": scale, "t_final": tf, "tau_blend": share * tf,
            "theta1_start": -sw * DEG, "theta1_end": sw * DEG}


def _torques(params, t=None):
    try:
        return coupled.coupled_torques(params, t)
    except (ParameterError, TrajectoryError):  # a move the HOBM cannot follow: refused, not a property
        assume(False)


@SETTINGS
@given(payload_mass=payload, scale=mass_scale, tf=t_final, share=blend_share, sw=swing,
       at=st.floats(0.03, 0.97))
def test_coupled_power_is_the_rate_of_change_ofenergy(payload_mass, scale, tf, share, sw, at):
    v = coupled.resolve(_coupled_params(payload_mass, scale, tf, share, sw))
    ml, mh = lwr.load_lwr_model(), coupled.hobm_model(v)
    h = 1e-5 * tf
    tk = at * tf
    # away from the blend's corners, where the acceleration jumps
    corners = np.array([0.0, v["tau_blend"], tf - v["tau_blend"], tf])
    assume(np.min(np.abs(corners - tk)) > 10 * h)
    r = _torques(v, np.array([tk - h, tk, tk + h]))
    e = [energy(ml, r.theta[k], r.dtheta[k], True) + energy(mh, r.phi[k], r.dphi[k], False) for k in (0, 2)]
    de = (e[1] - e[0]) / (2 * h)
    power = float(r.tau[1] @ r.dtheta[1])
    assert power == pytest.approx(de, rel=1e-5, abs=1e-5 * (1.0 + abs(r.tau[1]).max()))


@SETTINGS
@given(payload_mass=payload, scale=mass_scale, lam=st.floats(0.1, 10.0), tf=t_final, share=blend_share,
       sw=swing)
def test_coupled_hobm_part_is_linear_in_the_hobm_masses_and_affine_in_the_payload(payload_mass, scale, lam, tf,
                                                                                   share, sw):
    base = _coupled_params(payload_mass, scale, tf, share, sw)
    r1 = _torques(base)
    r2 = _torques({**base, "payload_mass": lam * payload_mass, "hobm_mass_scale": lam * scale})
    d1, d2 = r1.tau - r1.tau_lm, r2.tau - r2.tau_lm
    assert np.abs(d2 - lam * d1).max() <= 1e-9 * max(1.0, np.abs(d2).max())
    # the LWR's own torques do not see the HOBM at all
    assert np.array_equal(r1.tau_lm, r2.tau_lm)
    # affine in the payload alone: equal steps of mass give equal steps of torque
    d = [(lambda r: r.tau - r.tau_lm)(_torques({**base, "payload_mass": m}))
         for m in (payload_mass, payload_mass + 10.0, payload_mass + 20.0)]
    assert np.abs((d[2] - d[1]) - (d[1] - d[0])).max() <= 1e-9 * max(1.0, np.abs(d[2]).max())


@SETTINGS
@given(payload_mass=payload, scale=mass_scale, tf=t_final, share=blend_share, sw=swing, c=st.floats(0.5, 3.0))
def test_coupled_slower_moves_scale_the_inertial_torques_by_one_over_c_squared(payload_mass, scale, tf, share,
                                                                               sw, c):
    base = _coupled_params(payload_mass, scale, tf, share, sw)
    slow = {**base, "t_final": c * tf, "tau_blend": c * base["tau_blend"]}
    t = np.linspace(0.0, tf, 41)
    r1, rc = _torques(base, t), _torques(slow, c * t)
    assert np.abs(rc.theta - r1.theta).max() < 1e-12
    assert np.abs(rc.dtheta - r1.dtheta / c).max() < 1e-12 * max(1.0, np.abs(r1.dtheta).max())
    d1, dc = r1.tau - r1.tau_lm, rc.tau - rc.tau_lm
    assert np.abs(dc - d1 / c**2).max() <= 1e-9 * max(1.0, np.abs(d1).max())
    # the LWR alone: gravity stays, the inertial rest scales (gravity: MuJoCo's inverse dynamics at rest)
    grav = np.array([_at_rest(q) for q in r1.theta])
    assert np.abs((rc.tau_lm - grav) - (r1.tau_lm - grav) / c**2).max() <= 1e-9 * max(1.0, np.abs(r1.tau_lm).max())


def _at_rest(theta) -> np.ndarray:
    m = lwr.load_lwr_model()
    d = mujoco.MjData(m)
    d.qpos[:] = theta
    mujoco.mj_inverse(m, d)
    return d.qfrc_inverse.copy()


# ------------------------------------------------------------------------------ cable_lift_lwr
LWR = CableLiftLwrBackend()
lift_friction = st.one_of(st.just(0.0), st.floats(0.0, 60.0))
lift_mass = st.floats(10.0, 45.0)
lift_accel = st.floats(0.4, 2.2)
lift_cruise = st.floats(0.5, 2.0)


def _lift(friction, mass, acceleration, cruise, **extra):
    params = {"friction": friction, "payload_mass": mass, "acceleration": acceleration, "cruise_speed": cruise,
              "dwell": 0.3, **extra}
    o = LWR.simulate(params)  # one run, with its trace
    assert o.status == "done", o.reason
    return params, o


@SETTINGS
@given(friction=lift_friction, mass=lift_mass, acceleration=lift_accel, cruise=lift_cruise)
def test_lwr_hobm_term_does_the_robot_s_work_on_the_payload(friction, mass, acceleration, cruise):
    params, o = _lift(friction, mass, acceleration, cruise)
    tr = o.extra["trace"]
    dq = tr[[f"theta{i}_dot" for i in range(1, 7)]].to_numpy()
    tau = tr[[f"tau{i}" for i in range(1, 7)]].to_numpy()
    tau_lm = tr[[f"tau{i}_lwr" for i in range(1, 7)]].to_numpy()
    force = tr[["fx", "fy", "fz"]].to_numpy()
    _, vel, _ = cable_lift.move_of(resolve(params)).sample(tr["t"].to_numpy())
    lhs = np.einsum("ij,ij->i", tau - tau_lm, dq)
    rhs = np.einsum("ij,ij->i", force, vel)
    scale = np.abs(force).max() * np.abs(vel).max()
    assert np.abs(lhs - rhs).max() <= 1e-8 * scale


@SETTINGS
@given(friction=lift_friction, mass=lift_mass, acceleration=lift_accel, lam=st.floats(0.25, 4.0))
def test_lwr_utilisation_scales_inversely_with_the_ratings(friction, mass, acceleration, lam):
    rated = np.array([330.0, 330.0, 150.0, 56.0, 56.0, 56.0])
    r1 = LWR.simulate({"friction": friction, "payload_mass": mass, "acceleration": acceleration, "dwell": 0.3,
                       "rated_torque": list(rated)}).responses
    r2 = LWR.simulate({"friction": friction, "payload_mass": mass, "acceleration": acceleration, "dwell": 0.3,
                       "rated_torque": list(lam * rated)}).responses
    for i in range(1, 7):
        assert r2[f"torque_utilisation{i}"] == pytest.approx(r1[f"torque_utilisation{i}"] / lam, rel=1e-12)
        assert r2[f"peak_tau{i}"] == r1[f"peak_tau{i}"]
    assert r2["peak_torque_utilisation"] == pytest.approx(r1["peak_torque_utilisation"] / lam, rel=1e-12)
    assert r2["limiting_joint"] == r1["limiting_joint"]
    assert r2["peak_effort"] == r1["peak_effort"]


@settings(max_examples=3, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(friction=lift_friction, mass=lift_mass, acceleration=lift_accel)
def test_lwr_peak_utilisation_converges_as_the_time_step_halves(friction, mass, acceleration):
    peaks = [LWR.simulate({"friction": friction, "payload_mass": mass, "acceleration": acceleration,
                           "dwell": 0.3, "timestep": dt}).responses["peak_torque_utilisation"]
             for dt in (0.002, 0.001, 0.0005)]
    d1, d2 = abs(peaks[1] - peaks[0]), abs(peaks[2] - peaks[1])
    assert d1 < 5e-3 * peaks[2]
    # the finer pair agrees to 0.1 %; at zero friction the undamped swing after the stop makes
    # the changes of order 1e-4 and not monotone, so only their size is a law here
    assert d2 < 1e-3 * peaks[2]
