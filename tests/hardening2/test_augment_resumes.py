"""An interrupted `doe augment` resumes to the uninterrupted result: the same runs, byte-identical tables."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from doe.augment import augment_folder
from doe.pipeline import run_study
from doe_cases import stored_runs
from folder_checks import one_line

TABLES = ("design.csv", "results.csv")
DOE_TESTS = Path(__file__).resolve().parents[1] / "doe"
REPO = Path(__file__).resolve().parents[2]


def _finished(write_study, folder):
    study = write_study(name=f"{folder.name}.toml")
    run_study(study, out=folder)
    return study


def _reference(write_study, tmp_path, add):
    ref = tmp_path / "ref"
    study = _finished(write_study, ref)
    augment_folder(ref, add, study=study)
    return {n: (ref / n).read_bytes() for n in TABLES}


def _text(path) -> str:
    try:
        return path.read_text()
    except FileNotFoundError:  # between the old study's file and the new one
        return ""




@pytest.mark.parametrize("add", ["lhs:6", "lhs:3"])
def test_interrupted_augment_then_the_same_command_completes_it_once(write_study, tmp_path, add):
    want = _reference(write_study, tmp_path, add)
    out = tmp_path / "out"
    study = _finished(write_study, out)
    before = pd.read_csv(out / "design.csv")

    def stop(event):
        raise KeyboardInterrupt  # as Ctrl-C between two committed chunks, after study.json holds the new runs

    with pytest.raises(KeyboardInterrupt):
        augment_folder(out, add, study=study, progress=stop)
    assert "augment" in (out / "study.json").read_text()  # interrupted: a rerun must not add a 2nd batch
    s = augment_folder(out, add, study=study)
    n_new = int(add.split(":")[1])
    assert s.runs_total == len(before) + n_new  # not a second batch
    for name in TABLES:
        assert (out / name).read_bytes() == want[name], name
    # once completed, the same command adds a new batch, as it should
    assert augment_folder(out, add, study=study).runs_total == len(before) + 2 * n_new


def test_another_augmentation_waits_for_the_interrupted_one(write_study, tmp_path, doe):
    out = tmp_path / "out"
    study = _finished(write_study, out)

    def stop(event):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        augment_folder(out, "lhs:6", study=study, progress=stop)
    code, _, err = doe("augment", out, "--add", "center:3", "--study", study)
    line = one_line(err)
    assert code == 2 and "an interrupted `doe augment --add lhs:6` is not finished" in line, line


def test_kill_9_during_augment_then_the_same_command_gives_the_uninterrupted_tables(write_study, tmp_path):
    want = _reference(write_study, tmp_path, "lhs:6")
    out = tmp_path / "out"
    study = _finished(write_study, out)
    n0 = stored_runs(out / "runs.sqlite")
    # the same model, each run slowed down (at run time: its fingerprint, and so the runs' keys, stay)
    code = (f"import sys, time; sys.path.insert(0, {str(DOE_TESTS)!r}); import fakebackend;"
            "run = fakebackend.FakeBackend.run_batch;"
            "fakebackend.FakeBackend.run_batch = lambda self, p, pts, *a, **k: (time.sleep(0.4 * len(pts)), "
            "run(self, p, pts, *a, **k))[1];"
            "from sim_backend import registry; registry.BACKENDS['fake_hobm'] = 'fakebackend:FakeBackend';"
            "from doe.cli import main; sys.exit(main(sys.argv[1:]))")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-c", code, "augment", str(out), "--add", "lhs:6", "--study", str(study),
                             "--workers", "1"], cwd=tmp_path, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while proc.poll() is None and time.monotonic() < deadline and '"augment"' not in _text(out / "study.json"):
            time.sleep(0.01)
        time.sleep(0.3)  # inside the new runs' simulation
        assert proc.poll() is None, proc.stderr.read().decode()
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert '"augment"' in (out / "study.json").read_text()
    assert stored_runs(out / "runs.sqlite") < n0 + 6
    s = augment_folder(out, "lhs:6", study=study)
    assert s.runs_total == 21
    for name in TABLES:
        assert (out / name).read_bytes() == want[name], name
