"""The cable-lift responses and trace columns held to truths computed here, not by the backend.

* the robot's effort obeys F = m (a - g) - T with ``a`` the closed-form
  trapezoid acceleration and ``T`` the tension along the cable (tip - payload);
* the payload columns are the closed-form trapezoid position;
* each peak response is the trace's own maximum over the part of the cycle it
  names, the stop time being the closed-form L / v + v / a;
* per-joint friction and damping: the two-link arm's equations of motion (Table
  1, worked out by hand) leave on joint j exactly the torque of joint j's own
  friction law: |r_j| <= friction_j, reaching it while the joint slides
  (Coulomb), and r_j = -damping_j * phi_j' (viscous).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sim_backend import kinematics
from sim_backend.cable_lift import CableLiftBackend

B = CableLiftBackend()
TABLE1 = dict(m1=30.97, m2=23.56, l1=1.4, c1=0.57, c2=0.74, I1=9.28, I2=5.21)
START, END = np.array([1.3, 1.2, 1.0]), np.array([2.3, -0.6, 1.0])
G = 9.81


def trapezoid(t, a, vmax, start=START, end=END):
    """Closed-form rest-to-rest trapezoid: position [m], velocity [m/s], acceleration [m/s^2], stop time [s]."""
    t = np.asarray(t, float)
    length = float(np.linalg.norm(end - start))
    d = (end - start) / length
    v = min(vmax, np.sqrt(a * length))  # triangular when the cruise speed is not reached
    ta = v / a
    tm = length / v + ta
    s = np.select([t < 0, t < ta, t < tm - ta, t < tm],
                  [0.0, 0.5 * a * t**2, 0.5 * a * ta**2 + v * (t - ta), length - 0.5 * a * (tm - t) ** 2],
                  length)
    sd = np.select([t < 0, t < ta, t < tm - ta, t < tm], [0.0, a * t, v, a * (tm - t)], 0.0)
    sdd = np.select([t < 0, t < ta, t < tm - ta, t < tm], [0.0, a, 0.0, -a], 0.0)
    return start + s[:, None] * d, sd[:, None] * d, sdd[:, None] * d, tm


def cols(tr, *names):
    return tr[list(names)].to_numpy()


POINTS = [
    # trapezoidal (cruise reached), triangular (cap never reached), heavy and light payloads
    {"friction": 10.0, "payload_mass": 27.0, "acceleration": 1.7, "cruise_speed": 1.2, "dwell": 1.0},
    {"friction": 35.0, "payload_mass": 38.0, "acceleration": 0.8, "cruise_speed": 2.0, "dwell": 1.5},
    {"friction": 0.0, "payload_mass": 12.0, "acceleration": 2.4, "cruise_speed": 0.9, "dwell": 0.8},
]


@pytest.fixture(scope="module", params=range(len(POINTS)), ids=["trapezoid", "triangle", "frictionless"])
def run(request):
    p = POINTS[request.param]
    return p, B.simulate(p)


def test_payload_follows_the_closed_form_trapezoid(run):
    p, out = run
    tr = out.extra["trace"]
    pos, _, acc, tm = trapezoid(tr.t.to_numpy(), p["acceleration"], p["cruise_speed"])
    np.testing.assert_allclose(cols(tr, "payload_x", "payload_y", "payload_z"), pos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cols(tr, "payload_ax", "payload_ay", "payload_az"), acc, rtol=0, atol=1e-12)
    assert out.extra["stop_time"] == pytest.approx(tm, rel=1e-12)
    assert tr.t.iloc[-1] == pytest.approx(tm + p["dwell"], abs=0.002)


def test_force_law_from_the_trace_columns(run):
    """F = m (a - g) - T, with a the closed-form acceleration and T = tension (tip - payload) / |tip - payload|."""
    p, out = run
    tr = out.extra["trace"]
    _, _, acc, _ = trapezoid(tr.t.to_numpy(), p["acceleration"], p["cruise_speed"])
    m = p["payload_mass"]
    assert np.allclose(tr.tension, m * G, rtol=1e-12)  # the ideal balancer's constant tension
    cable = cols(tr, "tip_x", "tip_y", "tip_z") - cols(tr, "payload_x", "payload_y", "payload_z")
    pull = tr.tension.to_numpy()[:, None] * cable / np.linalg.norm(cable, axis=1)[:, None]
    force = m * (acc - np.array([0.0, 0.0, -G])) - pull
    scale = np.abs(force).max()
    np.testing.assert_allclose(cols(tr, "fx", "fy", "fz"), force, rtol=0, atol=1e-10 * scale)
    # the cable really leans: the horizontal pull is not only m a
    assert np.abs(pull[:, :2]).max() > 1.0


def _phase_bound(mag, t, lo, hi):
    """The sampled maximum of a phase [lo, hi) and the most a peak between its samples or at its
    ends can exceed it: one step of the steepest slope between its samples (a smooth piece)."""
    inside = (t >= lo - 1e-12) & (t < hi - 1e-12)
    m = mag[inside]
    slope = np.abs(np.diff(m)).max() if m.size > 1 else 0.0
    return m.max(), 1.5 * slope


def test_peak_responses_are_the_phases_peaks_split_at_the_closed_form_corners(run):
    """Each phase's peak is at least its largest sample and exceeds it by at most a step's worth of
    its own slope: the peak at a phase boundary that falls between steps is read from inside the
    phase (the jump of the prescribed acceleration at the boundary never leaks in)."""
    p, out = run
    tr = out.extra["trace"]
    t = tr.t.to_numpy()
    _, _, _, tm = trapezoid(t, p["acceleration"], p["cruise_speed"])
    f = cols(tr, "fx", "fy", "fz")
    mag = np.linalg.norm(f, axis=1)
    assert ((t > tm).sum() > 100) and ((t <= tm).sum() > 100)
    r = out.responses
    ta = min(p["cruise_speed"], np.sqrt(p["acceleration"] * float(np.linalg.norm(END - START)))) / p["acceleration"]
    for name, lo, hi in (("peak_effort_accelerating", 0.0, ta), ("peak_effort_braking", ta, tm),
                         ("peak_effort_after_stop", tm, np.inf)):
        sampled, step = _phase_bound(mag, t, lo, hi)
        assert sampled - 1e-12 <= r[name] <= sampled + step, name
    hmag = np.hypot(f[:, 0], f[:, 1])
    assert hmag.max() - 1e-12 <= r["peak_effort_horizontal"] <= hmag.max() + 1.5 * np.abs(np.diff(hmag)).max()
    # the phases partition the cycle, so the overall peak is exactly their largest (Model.maxima)
    parts = B.maxima["peak_effort"]
    assert r["peak_effort"] == max(r[c] for c in parts)
    assert r["peak_effort_motion"] == max(r["peak_effort_accelerating"], r["peak_effort_braking"])
    # the phases are different numbers here: the split itself is tested
    assert abs(r["peak_effort_motion"] - r["peak_effort_after_stop"]) > 0.5
    assert abs(r["peak_effort_accelerating"] - r["peak_effort_braking"]) > 0.5


def test_phase_peaks_converge_to_the_finely_sampled_peaks(run):
    """The peaks read at the study's 2 ms step agree with the largest samples of the same run at a
    step 8 times smaller (where a sample falls within 0.25 ms of every boundary) far better than the
    2 ms samples themselves do: the read-out, not the step, sets where a boundary peak is seen."""
    p, out = run
    fine = B.simulate({**p, "timestep": 0.00025})
    tr = fine.extra["trace"]
    t = tr.t.to_numpy()
    mag = np.linalg.norm(cols(tr, "fx", "fy", "fz"), axis=1)
    _, _, _, tm = trapezoid(t, p["acceleration"], p["cruise_speed"])
    coarse = out.extra["trace"]
    tc_, magc = coarse.t.to_numpy(), np.linalg.norm(cols(coarse, "fx", "fy", "fz"), axis=1)
    ta = min(p["cruise_speed"], np.sqrt(p["acceleration"] * float(np.linalg.norm(END - START)))) / p["acceleration"]
    for name, lo, hi in (("peak_effort_accelerating", 0.0, ta), ("peak_effort_braking", ta, tm)):
        ref = mag[(t < hi - 1e-12) & (t >= lo - 1e-12)].max()
        sampled = magc[(tc_ < hi - 1e-12) & (tc_ >= lo - 1e-12)].max()
        assert abs(out.responses[name] - ref) <= 0.02 + 0.25 * abs(sampled - ref), name


def _joint_residual(tr, dt):
    """M(phi) phi'' + h(phi, phi') - J^T f_tip with Table 1's textbook two-link arm: the joints' own torque."""
    m1, m2, l1, c1, c2, i1, i2 = (TABLE1[k] for k in ("m1", "m2", "l1", "c1", "c2", "I1", "I2"))
    q = cols(tr, "phi1", "phi2")[:-1]
    w_all = cols(tr, "phi1_dot", "phi2_dot")
    acc = np.diff(w_all, axis=0) / dt
    w, w_new = w_all[:-1], w_all[1:]
    c, s = np.cos(q[:, 1]), np.sin(q[:, 1])
    M = np.empty((len(q), 2, 2))
    M[:, 0, 0] = i1 + m1 * c1**2 + i2 + m2 * (l1**2 + c2**2 + 2 * l1 * c2 * c)
    M[:, 0, 1] = M[:, 1, 0] = i2 + m2 * (c2**2 + l1 * c2 * c)
    M[:, 1, 1] = i2 + m2 * c2**2
    h = np.stack([-m2 * l1 * c2 * s * (2 * w[:, 0] * w[:, 1] + w[:, 1] ** 2), m2 * l1 * c2 * s * w[:, 0] ** 2], axis=1)
    cable = cols(tr, "payload_x", "payload_y", "payload_z")[:-1] - cols(tr, "tip_x", "tip_y", "tip_z")[:-1]
    f_tip = tr.tension.to_numpy()[:-1, None] * cable / np.linalg.norm(cable, axis=1)[:, None]
    J = kinematics.jacobian(q[:, 0], q[:, 1], l1, 1.5)
    rhs = np.einsum("nji,nj->ni", J, f_tip[:, :2])
    return np.einsum("nij,nj->ni", M, acc) + h - rhs, w_new


@pytest.mark.parametrize("f1, f2", [(5.0, 25.0), (25.0, 5.0)])
def test_per_joint_coulomb_friction_acts_on_its_own_joint(f1, f2):
    """|r_j| <= friction_j at every step, and = friction_j while joint j slides (Coulomb's law)."""
    dt = 0.001
    out = B.simulate({"friction": 60.0, "friction1": f1, "friction2": f2, "timestep": dt, "acceleration": 1.5})
    r, w_new = _joint_residual(out.extra["trace"], dt)
    for j, fj in enumerate((f1, f2)):
        assert np.abs(r[:, j]).max() <= fj * (1 + 1e-9), (j, np.abs(r[:, j]).max())
        sliding = np.abs(w_new[:, j]) > 0.05
        assert sliding.sum() > 100  # both joints really move
        # sliding: the friction torque is the full friction_j against the motion
        np.testing.assert_allclose(r[sliding, j], -fj * np.sign(w_new[sliding, j]), rtol=0, atol=1e-6 * fj)


def test_locked_elbow_makes_one_rigid_link():
    """friction2 far above any load locks joint 2 (the arm turns as one body); friction1 = 0 lets joint 1 run free."""
    dt = 0.001
    out = B.simulate({"friction": 5.0, "friction1": 0.0, "friction2": 1e4, "timestep": dt, "acceleration": 1.5})
    tr = out.extra["trace"]
    r, _ = _joint_residual(tr, dt)
    assert np.abs(r[:, 0]).max() < 1e-9  # no friction on joint 1
    assert np.abs(r[:, 1]).max() > 100.0  # joint 2 holds a large torque without sliding away
    free = B.simulate({"friction": 5.0, "friction1": 1e4, "friction2": 0.0, "timestep": dt,
                       "acceleration": 1.5}).extra["trace"]
    # the locked joint only creeps (soft constraint); the free one swings through a large angle
    assert np.ptp(tr.phi2) < 0.05 < 0.5 < np.ptp(tr.phi1)
    assert np.ptp(free.phi1) < 0.05 < 0.5 < np.ptp(free.phi2)


def test_per_joint_viscous_damping_acts_on_its_own_joint():
    dt = 0.001
    d1, d2 = 12.0, 45.0
    out = B.simulate({"friction": 0.0, "damping": 99.0, "damping1": d1, "damping2": d2, "timestep": dt,
                      "acceleration": 1.5})
    r, w_new = _joint_residual(out.extra["trace"], dt)
    scale = np.abs(r).max()
    assert scale > 1.0
    np.testing.assert_allclose(r, -np.array([d1, d2]) * w_new, rtol=0, atol=1e-9 * scale)


def test_exported_mjcf_holds_per_joint_friction_and_damping(tmp_path):
    import mujoco

    path = B.export_mjcf({"friction": 9.0, "friction1": 3.0, "friction2": 8.0, "damping1": 0.5, "damping2": 2.5,
                          "payload_mass": 22.0}, tmp_path / "m.xml")
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.dof_frictionloss.tolist() == [3.0, 8.0]
    assert model.dof_damping.tolist() == [0.5, 2.5]
    assert model.actuator_biasprm[0, 0] == pytest.approx(-22.0 * G)


# ------------------------------------------------------------------ another gravity
# The ideal balancer carries m |g| whatever g is: F = m (a - g) - T with T = m |g| along the
# cable. On a vertical path the tip stays straight above the payload (the cable's pull on a
# link turning about a vertical axis has no moment about it), so F(t) = m a(t) exactly, for
# any payload and any gravity; on a level path the payload starts at rest under the tip, so
# F(0) = m a(0), the weight cancelled whatever it is.
GRAVITIES = [0.0, 1.62, 3.71, 24.79]  # none, the Moon, Mars, Jupiter
DEFAULT_CRUISE = 1.0  # the model's default cruise speed [m/s]


@pytest.mark.parametrize("g", GRAVITIES)
def test_balanced_vertical_move_costs_m_a_under_any_gravity(g):
    top = [1.3, 1.2, 1.8]
    p = {"gravity": g, "friction": 10.0, "payload_mass": 33.0, "acceleration": 1.3, "cruise_speed": 0.5,
         "end": top, "dwell": 0.3, "timestep": 0.004}
    out = B.simulate(p)
    tr = out.extra["trace"]
    _, _, acc, _ = trapezoid(tr.t.to_numpy(), 1.3, 0.5, end=np.array(top))
    np.testing.assert_allclose(tr.tension, 33.0 * g, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(cols(tr, "fx", "fy", "fz"), 33.0 * acc, rtol=0, atol=1e-6 * max(1.0, 33.0 * g))
    assert out.responses["peak_effort"] == pytest.approx(33.0 * 1.3, rel=1e-6)


@pytest.mark.parametrize("g", GRAVITIES)
def test_the_weight_cancels_at_the_start_under_any_gravity(g):
    m, a = 27.0, 0.9
    out = B.simulate({"gravity": g, "payload_mass": m, "acceleration": a, "dwell": 0.2, "timestep": 0.004})
    tr = out.extra["trace"]
    d = (END - START) / np.linalg.norm(END - START)
    np.testing.assert_allclose(cols(tr, "fx", "fy", "fz")[0], m * a * d, rtol=0, atol=1e-6 * max(1.0, m * g))
    # and the force law holds at every step with this gravity, not the Earth's
    _, _, acc, _ = trapezoid(tr.t.to_numpy(), a, DEFAULT_CRUISE)
    cable = cols(tr, "tip_x", "tip_y", "tip_z") - cols(tr, "payload_x", "payload_y", "payload_z")
    pull = m * g * cable / np.linalg.norm(cable, axis=1)[:, None]
    force = m * (acc - np.array([0.0, 0.0, -g])) - pull
    np.testing.assert_allclose(cols(tr, "fx", "fy", "fz"), force, rtol=0, atol=1e-9 * np.abs(force).max())


def test_a_cruise_that_drags_most_belongs_to_the_braking_phase():
    """Phases at the trapezoid's closed-form times ta = v / a, tc = L / v and tm = L / v + v / a:
    the acceleration phase is [0, ta), the braking one [ta, tm) (cruise and deceleration).
    Here (high friction, slow cruise) the cruise drags more than either ramp, so a cruise
    counted with the acceleration, or left out of the braking, shows."""
    a, v = 1.0, 0.6
    p = {"friction": 40.0, "payload_mass": 30.0, "acceleration": a, "cruise_speed": v, "dwell": 0.5}
    out = B.simulate(p)
    tr = out.extra["trace"]
    t = tr.t.to_numpy()
    length = float(np.linalg.norm(END - START))
    ta, tc, tm = v / a, length / v, length / v + v / a
    assert out.extra["stop_time"] == pytest.approx(tm, rel=1e-12)
    mag = np.linalg.norm(cols(tr, "fx", "fy", "fz"), axis=1)
    accel, accel_step = _phase_bound(mag, t, 0.0, ta)
    cruise, _ = _phase_bound(mag, t, ta, tc)
    decel, _ = _phase_bound(mag, t, tc, tm)
    assert cruise > max(accel, decel) + 10.0  # the premise
    r = out.responses
    assert accel - 1e-12 <= r["peak_effort_accelerating"] <= accel + accel_step
    braking, braking_step = _phase_bound(mag, t, ta, tm)
    assert braking == cruise
    assert braking - 1e-12 <= r["peak_effort_braking"] <= braking + braking_step


def test_a_swing_still_growing_at_the_dwells_end_is_smooth_in_the_dwell():
    """The cycle's end falls between steps as the dwell varies: the after-stop peak must not jump.

    With no friction and a short dwell the swing is still growing when the cycle ends, so
    the peak sits at the end; read off the last sample it is a sawtooth of about
    dt |dF/dt| (0.02 N here), read at the cycle's end it is smooth: over 41 dwells
    across four steps it departs from a quadratic by far less than that.
    """
    from sim_backend.cable_lift import CableLiftBackend

    m = CableLiftBackend.from_study(Path(__file__).resolve().parents[2] / "studies" / "cable_lift_ccd.toml")
    dwell = np.linspace(0.3, 0.304, 41)
    outs = m.run_batch(m.prepare(m.study_conditions),
                       [{"friction": 0.0, "payload_mass": 9.0, "acceleration": 1.2, "dwell": float(d)}
                        for d in dwell])
    v = np.array([o.responses["peak_effort_after_stop"] for o in outs])
    assert np.all(np.diff(v) > 0)  # still growing: the peak is at the end
    fit = np.polyval(np.polyfit(dwell, v, 2), dwell)
    assert np.max(np.abs(v - fit)) < 1e-4  # [N]
