"""kill -9 in the middle of refinement, then rerun: the same tables, nothing finished lost."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

from doe.pipeline import run_study
from doe.runner import run_campaign
from refine_backend import DELAY_VARIABLE
from refine_cases import study_text

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
TAIL = '\n[refine]\nkind = "quadratic"\nbudget = 60\nbatch = 6\ngrid = 3\n'


def _rows(db, kind=None):
    if not db.exists():
        return set()
    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=1.0)
        try:
            q = "SELECT key FROM runs" + (" WHERE kind = ?" if kind else "")
            return {k for (k,) in con.execute(q, (kind,) if kind else ())}
        finally:
            con.close()
    except sqlite3.OperationalError:  # table not created yet
        return set()


def test_kill_9_during_refinement_then_rerun(tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(study_text(shape="max2", friction_high=30.0, validation=10,
                                analysis_extra="limit_checks = [[10.0, 30.0]]", tail=TAIL))
    out, ref = tmp_path / "killed", tmp_path / "ref"
    # the child registers the closed-form backend before running the CLI
    code = ("import sys; sys.path.insert(0, %r); from sim_backend import registry; "
            "registry.BACKENDS['refine_fake'] = 'refine_backend:RefineBackend'; "
            "from doe.cli import main; sys.exit(main(sys.argv[1:]))" % str(HERE))
    # only the run that is killed is slowed, long enough to be caught mid-refinement; the resumed
    # and the uninterrupted runs go at full speed, on the same study text
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
               **{DELAY_VARIABLE: "0.02"})
    proc = subprocess.Popen([sys.executable, "-c", code, "run", str(study), "--out", str(out),
                             "--quiet", "--workers", "2"], cwd=tmp_path, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    db = out / "runs.sqlite"
    try:
        deadline = time.monotonic() + 120
        while len(_rows(db, "refine")) < 12 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        assert proc.poll() is None, "the study finished before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    before = _rows(db)
    assert not (out / "refine.csv").exists()

    s = run_study(study, out=out, workers=2, report=False)  # the tables are compared
    after = _rows(db)
    assert before <= after  # nothing finished is lost ...
    assert s.runs_simulated == len(after) - len(before)  # ... nor simulated twice

    run_campaign(study, out=ref, workers=1)  # uninterrupted, one thread; tables only, no report
    for name in ("refine.csv", "limits.csv", "limit_check.csv", "results.csv", "validation.csv"):
        assert (out / name).read_bytes() == (ref / name).read_bytes(), name
    assert _rows(ref / "runs.sqlite") == after
