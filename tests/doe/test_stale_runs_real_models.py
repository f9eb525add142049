"""A changed study never reuses stale runs, on the real cable-lift and coupled models.

The fake backend's fingerprint is the test's own; here the real models'
fingerprints are held to the documented rule (README: each run is keyed by a
hash of the model, every fixed parameter and the point): changing any fixed
parameter gives another fingerprint, and a campaign re-run after such a change
re-simulates every run and gives the results of a fresh folder.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

import sim_backend

from doe.pipeline import run_study
from doe.runner import run_campaign
from real_study import CRASH_STUDY
from sim_backend.cable_lift import CableLiftBackend
from sim_backend.coupled import CoupledBackend

#: a value != the default for every kind of parameter (numbers, vectors, words)
CABLE_CHANGES = {"link1_mass": 31.5, "link2_inertia": 5.3, "column": [0.05, 0.0], "column_height": 2.55,
                 "payload_mass": 31.0, "friction": 11.0, "friction1": 9.0, "friction2": 12.0,
                 "damping": 0.5, "damping1": 0.2, "damping2": 0.3, "gravity": 9.8, "timestep": 0.0025,
                 "friction_timeconst": 0.005, "min_margin": 0.12, "lwr_base": [1.5, 0.15, 1.0],
                 "lwr_yaw": 0.1, "start": [1.3, 1.15, 1.0], "end": [2.3, -0.55, 1.0], "acceleration": 1.1,
                 "cruise_speed": 0.9, "dwell": 2.5, "link1_com": 0.58, "link2_length": 1.49}
COUPLED_CHANGES = {"payload_mass": 21.0, "t_final": 2.1, "hobm_base_dx": 0.05, "hobm_height": 0.65,
                   "tau_blend": 0.25, "theta2": -0.8}


@pytest.mark.parametrize("backend, changes", [(CableLiftBackend(), CABLE_CHANGES),
                                              (CoupledBackend(), COUPLED_CHANGES)], ids=["cable", "coupled"])
def test_every_fixed_parameter_enters_the_fingerprint(backend, changes):
    base = backend.fingerprint(backend.prepare({}))
    assert backend.fingerprint(backend.prepare({})) == base  # stable
    seen = {base}
    for name, value in changes.items():
        assert name in backend.parameters, name
        fp = backend.fingerprint(backend.prepare({name: value}))
        assert fp not in seen, f"changing {name} left the fingerprint unchanged"
        seen.add(fp)



@pytest.mark.parametrize("backend", [CableLiftBackend(), CoupledBackend()], ids=["cable", "coupled"])
def test_every_model_file_enters_the_fingerprint(backend, tmp_path):
    """The MJCF files of the model folders a model documents (its READMEs' folders) are its
    sources, and a changed byte in any of them gives another fingerprint."""
    root = Path(sim_backend.__file__).resolve().parent
    on_disk = {p.resolve() for r in backend.readmes for p in (root / r).parent.glob("*.xml")}
    assert on_disk and {Path(s).resolve() for s in backend.sources} == on_disk
    copies = []
    for i, src in enumerate(backend.sources):
        c = tmp_path / f"{i}_{Path(src).name}"
        c.write_bytes(Path(src).read_bytes())
        copies.append(c)
    model = type(backend)()
    model.sources = tuple(copies)
    base = model.fingerprint(model.prepare({}))
    assert base == backend.fingerprint(backend.prepare({}))
    seen = {base}
    for c in copies:
        c.write_bytes(c.read_bytes() + b"<!-- edited -->")
        fp = model.fingerprint(model.prepare({}))
        assert fp not in seen, f"editing {c.name} left the fingerprint unchanged"
        seen.add(fp)


def _cable_study(tmp_path, model_extra: str):
    text = CRASH_STUDY.format(levels=2).replace("[model]\n", "[model]\n" + model_extra)
    path = tmp_path / "study.toml"
    path.write_text(text)
    return path


def test_changed_fixed_parameter_re_simulates_the_real_cable_lift(tmp_path):
    out = tmp_path / "out"
    first = run_study(_cable_study(tmp_path, ""), out=out, workers=1, report=False)
    assert first.runs_simulated == 8
    before = pd.read_csv(out / "results.csv")
    # more damping on joint 2 only: a fixed parameter, not a factor
    changed = _cable_study(tmp_path, "damping2 = 20.0\n")
    again = run_study(changed, out=out, workers=1, report=False)
    assert again.runs_simulated == 8
    after = pd.read_csv(out / "results.csv")
    fresh = run_campaign(changed, out=tmp_path / "fresh", workers=1)  # tables only, no report
    assert fresh.runs_simulated == 8
    assert (out / "results.csv").read_bytes() == (tmp_path / "fresh" / "results.csv").read_bytes()
    assert (after.peak_effort_after_stop != before.peak_effort_after_stop).all()
    # and back: the first runs are still stored, nothing is simulated
    assert run_study(_cable_study(tmp_path, ""), out=out, workers=1, report=False).runs_simulated == 0
    pd.testing.assert_frame_equal(pd.read_csv(out / "results.csv"), before)


COUPLED_STUDY = """\
[study]
name = "coupled_stale"
model = "coupled_lwr"

[[factors]]
name = "mass"
units = "kg"
parameter = "payload_mass"
low = 10.0
high = 30.0

[design]
type = "full-factorial"
levels = 3

[trajectory]
tau_blend = {blend}

[[responses]]
name = "peak_tau_max_hobm"

[analysis]
validation_runs = 0
fit = false
"""


def test_changed_fixed_parameter_re_simulates_the_real_coupled_model(tmp_path):
    path, out = tmp_path / "c.toml", tmp_path / "out"
    path.write_text(COUPLED_STUDY.format(blend=0.2))
    assert run_study(path, out=out, workers=1, report=False).runs_simulated == 3
    before = pd.read_csv(out / "results.csv")
    path.write_text(COUPLED_STUDY.format(blend=0.3))  # longer blends: gentler accelerations
    assert run_study(path, out=out, workers=1, report=False).runs_simulated == 3
    after = pd.read_csv(out / "results.csv")
    run_campaign(path, out=tmp_path / "fresh", workers=1)  # tables only, no report
    assert (out / "results.csv").read_bytes() == (tmp_path / "fresh" / "results.csv").read_bytes()
    assert (after.peak_tau_max_hobm != before.peak_tau_max_hobm).all()


@pytest.mark.parametrize("backend", [CableLiftBackend(), CoupledBackend()], ids=["cable", "coupled"])
def test_the_model_version_enters_the_fingerprint(backend, monkeypatch):
    base = backend.fingerprint(backend.prepare({}))
    monkeypatch.setattr(type(backend), "version", backend.version + ".1")
    assert type(backend)().fingerprint(type(backend)().prepare({})) != base


def test_a_new_model_version_re_simulates_every_stored_run(tmp_path, monkeypatch):
    """A model's version is bumped when its responses are defined anew (cable_lift.VERSION): the
    runs stored under the old version must not be tabulated as the new model's."""
    path, out = _cable_study(tmp_path, ""), tmp_path / "out"
    assert run_campaign(path, out=out, workers=1).runs_simulated == 8
    assert run_campaign(path, out=out, workers=1).runs_simulated == 0
    monkeypatch.setattr(CableLiftBackend, "version", CableLiftBackend.version + ".1")
    assert run_campaign(path, out=out, workers=1).runs_simulated == 8
