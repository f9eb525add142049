"""The cable-lift HOBM's physics across its documented domain (Hypothesis draws the points).

Each property is a law of the model's equations, checked on the trace with numbers worked
out here (Table 1's arm by hand, the closed-form trapezoid), never with the backend's own:

* energy: the robot's work on the payload, int F . v dt, goes into the arm's kinetic energy,
  the constant-tension cable's potential T L and the joints' losses, int damping phi'^2 dt
  plus Coulomb's, which lies between int friction |phi'| dt over the sliding steps and over
  all (a level path: the payload's own energy is the same at rest at both ends);
* the balanced mechanism: on a vertical path the cable stays vertical, so F(t) = m a(t) for
  any payload, gravity and friction, and F = 0 whenever the payload is at rest;
* scaling: the equations are homogeneous of degree one in the masses, inertias, friction
  and damping together, so scaling them all by lambda scales every effort by lambda and
  leaves the motion unchanged (at a fixed arm the effort is not affine in the payload mass,
  since the cable's pull drives the arm; on a vertical path it is: F = m a);
* symmetry: the path mirrored in the vertical plane through the column's axis, with the
  elbow on the other side, mirrors the motion (phi -> -phi, F_y -> -F_y) and leaves every
  peak unchanged;
* convergence: halving the time step twice, the peak effort changes by less than 0.5 % and
  the second change is no larger than the first (to 5e-5 of the peak).

Runs are short (0.3-0.5 s of dwell) and the draws few and derandomised, so the file costs a
few seconds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, assume, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from sim_backend.cable_lift import CableLiftBackend, check_path, resolve  # noqa: E402
from sim_backend.errors import TrajectoryError  # noqa: E402
from sim_backend.trajectory import TrapezoidalMove  # noqa: E402

B = CableLiftBackend()
TABLE1 = dict(m1=30.97, m2=23.56, l1=1.4, c1=0.57, c2=0.74, I1=9.28, I2=5.21)
START, END = [1.3, 1.2, 1.0], [2.3, -0.6, 1.0]
SETTINGS = settings(max_examples=8, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])

# the model's documented domain (PARAMETERS), cut to what a study of it would use
friction = st.one_of(st.just(0.0), st.floats(0.0, 60.0))
damping = st.one_of(st.just(0.0), st.floats(0.0, 30.0))
mass = st.floats(5.0, 60.0)
acceleration = st.floats(0.3, 3.0)
cruise = st.floats(0.3, 2.0)
gravity = st.one_of(st.just(9.81), st.floats(0.0, 25.0))


def _arm_energy(tr, scale=1.0):
    """Kinetic energy of Table 1's two-link arm about vertical axes, by hand [J]."""
    m1, m2, l1, c1, c2, I1, I2 = (TABLE1[k] for k in ("m1", "m2", "l1", "c1", "c2", "I1", "I2"))
    m1, m2, I1, I2 = (scale * x for x in (m1, m2, I1, I2))
    cos2 = np.cos(tr.phi2.to_numpy())
    w1, w2 = tr.phi1_dot.to_numpy(), tr.phi2_dot.to_numpy()
    a = I1 + m1 * c1**2 + I2 + m2 * (l1**2 + c2**2 + 2 * l1 * c2 * cos2)
    b = I2 + m2 * (c2**2 + l1 * c2 * cos2)
    c = I2 + m2 * c2**2
    return 0.5 * a * w1**2 + b * w1 * w2 + 0.5 * c * w2**2


def _integral(y, t):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def _xyz(tr, prefix):
    return tr[[f"{prefix}x", f"{prefix}y", f"{prefix}z"]].to_numpy()


@SETTINGS
@given(friction=friction, damping=damping, mass=mass, acceleration=acceleration, cruise=cruise)
def test_the_robots_work_is_the_arms_energy_plus_the_joints_losses(friction, damping, mass, acceleration,
                                                                    cruise):
    p = {"friction": friction, "damping": damping, "payload_mass": mass, "acceleration": acceleration,
         "cruise_speed": cruise, "dwell": 0.5, "timestep": 0.001}
    out = B.simulate(p)
    assert out.status == "done"
    tr = out.extra["trace"]
    t = tr.t.to_numpy()
    move = TrapezoidalMove(tuple(START), tuple(END), acceleration, cruise, 0.5)
    v = move.sample(t)[1]  # the payload's closed-form velocity
    power = np.einsum("ij,ij->i", _xyz(tr, "f"), v)
    work, gross = _integral(power, t), _integral(np.abs(power), t)
    w = tr[["phi1_dot", "phi2_dot"]].to_numpy()
    viscous = _integral(damping * (w ** 2).sum(axis=1), t)
    # Coulomb's torque is the full friction while a joint slides and less while it sticks
    # (MuJoCo's soft dry friction creeps at ~1e-3 rad/s there): its loss lies between the
    # sliding steps' friction |phi'| and every step's
    coulomb_most = _integral(friction * np.abs(w).sum(axis=1), t)
    coulomb_least = _integral(friction * (np.abs(w) * (np.abs(w) > 0.01)).sum(axis=1), t)
    ke = _arm_energy(tr)
    cable = np.linalg.norm(_xyz(tr, "tip_") - _xyz(tr, "payload_"), axis=1)
    stored = ke[-1] - ke[0] + mass * 9.81 * (cable[-1] - cable[0])
    # the integrator's own error grows with the energy that flows in and out, not the net work
    tol = 2e-3 * (gross + coulomb_most + viscous + ke.max()) + 1e-3
    assert stored + viscous + coulomb_least - tol <= work <= stored + viscous + coulomb_most + tol
    if friction == 0.0:  # viscous losses alone are exact: the balance is an equality
        assert work == pytest.approx(stored + viscous, abs=tol)


@SETTINGS
@given(radius=st.floats(0.6, 2.6), angle=st.floats(-math.pi, math.pi), low=st.floats(0.3, 1.2),
       rise=st.floats(0.2, 0.9), mass=mass, gravity=gravity, friction=friction,
       acceleration=acceleration, up=st.booleans())
def test_a_balanced_vertical_move_costs_m_a_and_nothing_at_rest(radius, angle, low, rise, mass, gravity,
                                                                 friction, acceleration, up):
    x, y = radius * math.cos(angle), radius * math.sin(angle)
    a_end, b_end = [x, y, low], [x, y, low + rise]
    start, end = (a_end, b_end) if up else (b_end, a_end)
    p = {"start": start, "end": end, "payload_mass": mass, "gravity": gravity, "friction": friction,
         "acceleration": acceleration, "cruise_speed": 0.8, "dwell": 0.3, "timestep": 0.004}
    try:
        check_path(resolve(p))
    except TrajectoryError:
        assume(False)  # a point the HOBM cannot reach (or a singular one): outside the domain
    out = B.simulate(p)
    tr = out.extra["trace"]
    t = tr.t.to_numpy()
    move = TrapezoidalMove(tuple(start), tuple(end), acceleration, 0.8, 0.3)
    acc = move.sample(t)[2]
    f = _xyz(tr, "f")
    np.testing.assert_allclose(f, mass * acc, rtol=0, atol=1e-7 * mass * max(gravity, 1.0))
    rest = t > move.motion_time + 1e-9
    assert rest.sum() > 10 and np.abs(f[rest]).max() <= 1e-7 * mass * max(gravity, 1.0)
    assert out.responses["peak_effort"] == pytest.approx(mass * acceleration, rel=1e-7)


@SETTINGS
@given(lam=st.floats(0.1, 10.0), friction=friction, damping=damping, mass=mass, acceleration=acceleration)
def test_scaling_every_mass_and_loss_scales_every_effort(lam, friction, damping, mass, acceleration):
    base = {"friction": friction, "damping": damping, "payload_mass": mass, "acceleration": acceleration,
            "dwell": 0.3}
    scaled = {**base, "friction": lam * friction, "damping": lam * damping, "payload_mass": lam * mass,
              "link1_mass": lam * TABLE1["m1"], "link2_mass": lam * TABLE1["m2"],
              "link1_inertia": lam * TABLE1["I1"], "link2_inertia": lam * TABLE1["I2"]}
    a, b = B.simulate(base), B.simulate(scaled)
    for name, value in a.responses.items():
        assert b.responses[name] == pytest.approx(lam * value, rel=1e-9, abs=1e-9 * lam * mass), name
    ta, tb = a.extra["trace"], b.extra["trace"]
    np.testing.assert_allclose(tb[["phi1", "phi2"]], ta[["phi1", "phi2"]], rtol=0, atol=1e-9)


@SETTINGS
@given(friction=friction, damping=damping, mass=mass, acceleration=acceleration, cruise=cruise,
       dy=st.floats(-0.3, 0.3))
def test_a_mirrored_path_mirrors_the_motion_and_keeps_every_peak(friction, damping, mass, acceleration,
                                                                  cruise, dy):
    start, end = [1.3, 1.2 + dy, 1.0], [2.3, -0.6 + dy, 1.0]
    p = {"friction": friction, "damping": damping, "payload_mass": mass, "acceleration": acceleration,
         "cruise_speed": cruise, "dwell": 0.3, "start": start, "end": end, "elbow": "right"}
    mirror = {**p, "start": [start[0], -start[1], start[2]], "end": [end[0], -end[1], end[2]],
              "elbow": "left"}
    try:
        check_path(resolve(p))
    except TrajectoryError:
        assume(False)
    a, b = B.simulate(p), B.simulate(mirror)
    for name, value in a.responses.items():
        assert b.responses[name] == pytest.approx(value, rel=1e-9), name
    ta, tb = a.extra["trace"], b.extra["trace"]
    np.testing.assert_allclose(tb[["phi1", "phi2"]], -ta[["phi1", "phi2"]], rtol=0, atol=1e-9)
    np.testing.assert_allclose(tb[["fx", "fz"]], ta[["fx", "fz"]], rtol=0, atol=1e-8 * mass)
    np.testing.assert_allclose(tb["fy"], -ta["fy"], rtol=0, atol=1e-8 * mass)


@SETTINGS
@given(friction=friction, damping=damping, mass=mass, acceleration=acceleration, cruise=cruise)
def test_the_peak_effort_converges_as_the_time_step_halves(friction, damping, mass, acceleration, cruise):
    # the cycle ends on a whole 2 ms step (so on a step of every time step here): the last
    # piece's peak is not extrapolated to the cycle's end, so a peak still rising there would
    # otherwise move with where the last step falls, not with the integration
    tm = TrapezoidalMove(tuple(START), tuple(END), acceleration, cruise, 0.0).motion_time
    dwell = math.ceil((tm + 0.3) / 0.002) * 0.002 - tm
    p = {"friction": friction, "damping": damping, "payload_mass": mass, "acceleration": acceleration,
         "cruise_speed": cruise, "dwell": dwell}
    peaks = [B.simulate({**p, "timestep": dt}).responses["peak_effort"] for dt in (0.002, 0.001, 0.0005)]
    first, second = abs(peaks[0] - peaks[1]), abs(peaks[1] - peaks[2])
    assert first <= 5e-3 * peaks[2]  # the shipped 2 ms step is within 0.5 % of the finer ones
    # (stick-slip of the soft dry friction leaves a few 1e-5 of the peak that does not converge)
    assert second <= first + 5e-5 * peaks[2]  # the change does not grow as the step halves
