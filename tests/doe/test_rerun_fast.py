"""A rerun of a finished folder with nothing changed (doe.rerun): nothing heavy imported, every file kept.

A small study of the real coupled model (MuJoCo) is run once in a fresh
interpreter; the same command again, in another fresh interpreter, must import
neither MuJoCo nor matplotlib (nor numpy, pandas or statsmodels), leave every
file of the folder byte for byte (all but ``timings.json``, which describes
this invocation, the lock's pid and the manifest's entry for ``timings.json``)
and say that it simulated nothing. A changed study or an edited file takes the
full path again.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

STUDY = """\
[study]
name = "rerun_small"
seed = 3
model = "coupled_lwr"

[[factors]]
name = "mass"
units = "kg"
low = 10.0
high = 40.0
parameter = "payload_mass"

[[factors]]
name = "motion_time"
units = "s"
low = 1.5
high = 3.0
parameter = "t_final"

[design]
type = "full-factorial"
levels = 2

[model]
hobm_base = [-2.2, -0.2]
hobm_height = 0.6
hobm_elbow = "right"

[trajectory]
tau_blend = 0.2
theta1_start = -0.6981317007977318
theta1_end = 0.6981317007977318
theta2 = -0.7853981633974483
theta3 = 1.5707963267948966
theta4 = -3.9269908169872414
theta5 = 1.5707963267948966
theta6 = 0.0

[[responses]]
name = "peak_tau_max_hobm"

[analysis]
response = "peak_tau_max_hobm"
validation_runs = 0
fit = false
"""

HEAVY = ("mujoco", "matplotlib", "numpy", "pandas", "statsmodels", "sklearn", "scipy", "surrogate")

#: run `doe run` in this interpreter and print the heavy modules it imported (JSON) on the last line
DRIVER = """\
import json, sys
from doe.cli import main
rc = main(["run", sys.argv[1], "--out", sys.argv[2], "--quiet"])
print(json.dumps({"rc": rc, "imported": [m for m in %r if m in sys.modules]}))
""" % (HEAVY,)


def doe_run(study: Path, out: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    p = subprocess.run([sys.executable, "-c", DRIVER, str(study), str(out)], cwd=REPO, env=env,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    root = tmp_path_factory.mktemp("rerun")
    study = root / "s.toml"
    study.write_text(STUDY)
    out = root / "out"
    first = doe_run(study, out)
    # the fresh run did import what it needed: the check below is not vacuous
    assert {"mujoco", "matplotlib", "numpy"} <= set(first["imported"])
    return study, out


def test_rerun_of_a_finished_folder_imports_nothing_heavy_and_keeps_every_byte(finished):
    study, out = finished
    before = snapshot(out)
    assert "report.html" in before and any(n.startswith("figures/") for n in before)
    again = doe_run(study, out)
    assert again["rc"] == 0 and again["imported"] == []
    after = snapshot(out)
    assert sorted(after) == sorted(before)  # nothing added, nothing removed
    changed = sorted(n for n in before if after[n] != before[n])
    assert set(changed) <= {"timings.json", "manifest.json", "runs.lock"}, changed
    # the manifest changed only in timings.json's entry (the file this invocation wrote)
    m0, m1 = (json.loads(x["manifest.json"]) for x in (before, after))
    assert {k: v for k, v in m0["files"].items() if k != "timings.json"} == \
           {k: v for k, v in m1["files"].items() if k != "timings.json"}
    assert m0["run"] == m1["run"]
    t = json.loads(after["timings.json"])
    assert t["runs_simulated"] == 0 and t["simulation_seconds"] == 0.0 and t["runs_total"] == 4
    assert t["study_hash"] == json.loads(before["timings.json"])["study_hash"]


def test_a_folder_held_by_another_run_is_refused_as_before(finished):
    from doe.folder.store import FolderLock

    study, out = finished
    before = snapshot(out)
    with FolderLock(out):  # a run in progress
        p = subprocess.run([sys.executable, "-m", "doe", "run", str(study), "--out", str(out), "--quiet"],
                           cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)}, capture_output=True,
                           text=True, timeout=600)
    assert p.returncode == 2 and "another doe run" in p.stderr and f"pid {os.getpid()}" in p.stderr
    after = snapshot(out)
    assert {n for n in before if after.get(n) != before[n]} <= {"runs.lock"}


def test_an_edited_file_or_a_changed_study_takes_the_full_path(finished, tmp_path):
    study, out = finished
    # an edited table: the full path runs (it imports the model) and makes the table again
    results = out / "results.csv"
    good = results.read_bytes()
    results.write_bytes(good.replace(b"done", b"DONE", 1))
    r = doe_run(study, out)
    assert "mujoco" in r["imported"] and results.read_bytes() == good
    # which records the folder again: the next rerun has nothing to do
    assert doe_run(study, out)["imported"] == []

    # a changed study (a different seed) in the same folder is never answered from the record
    changed = tmp_path / "s.toml"
    changed.write_text(STUDY.replace("seed = 3", "seed = 4"))
    r = doe_run(changed, out)
    assert "mujoco" in r["imported"]
    assert json.loads((out / "study.json").read_text())["study"]["seed"] == 4
