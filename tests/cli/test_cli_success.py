"""``doe simulate`` and ``doe design`` on their success paths, held to truths outside the code.

* the printed peaks are the trace CSV's own maxima (|F| over the cycle, split at
  the closed-form stop time);
* a vector ``--set start=[...]`` moves the path: the trace starts there and the
  payload runs on the straight line to the end;
* the exported MJCF, loaded by plain ``mujoco.MjModel.from_xml_path`` and
  stepped by a plain ``mj_step`` loop along the closed-form trapezoid,
  reproduces the printed peak effort;
* ``doe design`` writes the textbook CCD in natural and coded units.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pandas as pd
import pytest

from doe.cli import main

REPO = __import__("pathlib").Path(__file__).resolve().parents[2]
CCD = REPO / "studies" / "cable_lift_ccd.toml"


def _printed(text: str) -> dict[str, float]:
    out = {}
    for line in text.splitlines():
        name, value, *_ = line.split()
        out[name] = float(value)
    return out


def _trapezoid(t, start, end, a, vmax):
    start, end = np.asarray(start, float), np.asarray(end, float)
    length = np.linalg.norm(end - start)
    d = (end - start) / length
    v = min(vmax, np.sqrt(a * length))
    ta, tm = v / a, length / v + v / a
    s = np.select([t < ta, t < tm - ta, t < tm],
                  [0.5 * a * t**2, 0.5 * a * ta**2 + v * (t - ta), length - 0.5 * a * (tm - t) ** 2], length)
    acc = np.select([t < ta, t < tm - ta, t < tm], [a, 0.0, -a], 0.0)
    return start + s[:, None] * d, acc[:, None] * d, tm


START = [1.35, 1.15, 1.05]


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sim")
    trace, xml = folder / "trace.csv", folder / "model.xml"
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["simulate", str(CCD), "--set", "friction=22", "--set", "mass=33", "--set", "acceleration=1.6",
                     "--set", f"start={START}".replace(" ", ""), "--set", "dwell=1.5",
                     "--trace", str(trace), "--export-mjcf", str(xml)])
    assert code == 0
    return _printed(buf.getvalue()), pd.read_csv(trace), xml


def test_printed_peaks_are_the_trace_maxima_split_at_the_closed_form_stop(simulated):
    printed, tr, _ = simulated
    t = tr.t.to_numpy()
    _, _, tm = _trapezoid(t, START, [2.3, -0.6, 1.0], 1.6, 2.0)  # cruise_speed = 2 in the study
    assert printed["stop_time"] == pytest.approx(tm, abs=5e-4)
    f = tr[["fx", "fy", "fz"]].to_numpy()
    mag = np.linalg.norm(f, axis=1)
    moving = t <= tm
    # each peak is at least its phase's largest sample, and more by at most a step of its slope
    # (a peak at a phase boundary between two steps is read from inside the phase)
    hmag = np.hypot(f[:, 0], f[:, 1])
    for name, series, inside in (("peak_effort", mag, slice(None)), ("peak_effort_motion", mag, moving),
                                 ("peak_effort_after_stop", mag, ~moving),
                                 ("peak_effort_horizontal", hmag, slice(None))):
        sampled, slope = series[inside].max(), np.abs(np.diff(series[inside])).max()
        assert sampled - 5e-4 <= printed[name] <= sampled + slope + 5e-4, name  # printed with 3 decimals
    assert t[-1] == pytest.approx(tm + 1.5, abs=0.002)


def test_vector_set_moves_the_start_of_the_path(simulated):
    _, tr, _ = simulated
    pos = tr[["payload_x", "payload_y", "payload_z"]].to_numpy()
    want, _, _ = _trapezoid(tr.t.to_numpy(), START, [2.3, -0.6, 1.0], 1.6, 2.0)
    np.testing.assert_allclose(pos, want, rtol=0, atol=1e-12)
    # the cable hangs from the tip straight above the start at t = 0: column_height - start z = 1.45 m
    assert tr.tip_x[0] == pytest.approx(START[0], abs=1e-6) and tr.tip_y[0] == pytest.approx(START[1], abs=1e-6)
    assert tr.tip_z[0] - tr.payload_z[0] == pytest.approx(2.5 - START[2], abs=1e-12)


def test_exported_mjcf_reproduces_the_peak_effort_with_plain_mujoco(simulated):
    printed, tr, xml = simulated
    m = mujoco.MjModel.from_xml_path(str(xml))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("start").id)
    mass = 33.0
    assert m.dof_frictionloss.tolist() == [22.0, 22.0]
    assert m.actuator_biasprm[0, 0] == pytest.approx(-mass * 9.81)
    t = np.arange(len(tr)) * m.opt.timestep
    pos, acc, _ = _trapezoid(t, START, [2.3, -0.6, 1.0], 1.6, 2.0)
    g = np.array([0.0, 0.0, -9.81])
    tip, grip = m.site("tip").id, m.site("grip").id
    mags = np.empty(len(t))
    for k in range(len(t)):
        d.mocap_pos[0] = pos[k]
        mujoco.mj_step(m, d)  # sensors and site positions: the state the step started from
        cable = d.site_xpos[tip] - d.site_xpos[grip]
        tension = -d.actuator_force[0]
        force = mass * (acc[k] - g) - tension * cable / np.linalg.norm(cable)
        mags[k] = float(np.linalg.norm(force))
    # plain MuJoCo's samples are the trace's; the peak is at least their largest, and more by at
    # most a step of their slope (where the peak falls between two steps)
    np.testing.assert_allclose(mags, np.linalg.norm(tr[["fx", "fy", "fz"]].to_numpy(), axis=1), rtol=0, atol=2e-3)
    slope = np.abs(np.diff(mags)).max()
    assert mags.max() - 5e-4 <= printed["peak_effort"] <= mags.max() + slope + 5e-4


def test_design_writes_the_textbook_ccd(tmp_path, capsys):
    assert main(["design", str(CCD), "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert f"wrote {tmp_path / 'design.csv'} (15 runs)" in text
    d = pd.read_csv(tmp_path / "design.csv")
    assert list(d.columns) == ["run_id", "friction", "mass", "acceleration",
                               "friction_coded", "mass_coded", "acceleration_coded"]
    coded = d[["friction_coded", "mass_coded", "acceleration_coded"]].to_numpy()
    alpha = 8 ** 0.25
    corners = np.all(np.abs(coded) == 1.0, axis=1)
    axial = np.sum(coded != 0.0, axis=1) == 1
    centre = np.all(coded == 0.0, axis=1)
    assert corners.sum() == 8 and axial.sum() == 6 and centre.sum() == 1  # center = 1
    np.testing.assert_allclose(np.abs(coded[axial]).max(axis=1), alpha, rtol=1e-12)
    for name, lo, hi in (("friction", 15.0, 45.0), ("mass", 20.0, 40.0), ("acceleration", 0.6, 2.0)):
        np.testing.assert_allclose(d[name], (lo + hi) / 2 + d[f"{name}_coded"] * (hi - lo) / 2, rtol=1e-14)
    # nothing simulated; only the manifest beside it, which makes the folder hobm-doe's
    assert sorted(tmp_path.iterdir()) == [tmp_path / "design.csv", tmp_path / "manifest.json"]
    assert "friction_coded" in text and len(text.splitlines()) == 15 + 2
