"""kill -9 in the middle of a 1000-run campaign of the real backend, then resume.

The resumed folder must hold exactly the results of an uninterrupted run
(results.csv byte for byte), with every run stored once; while the killed run
was alive, a second ``doe run`` on its folder was refused.
"""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time


from doe_cases import REPO
from doe.cli import main
from doe.pipeline import run_study
from doe.runner import run_campaign
from doe_cases import stored_runs
from real_study import CRASH_STUDY




def test_kill_9_then_rerun_completes_with_identical_results(tmp_path, capsys):
    study = tmp_path / "crash.toml"
    study.write_text(CRASH_STUDY.format(levels=10))
    ref, out = tmp_path / "ref", tmp_path / "killed"

    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-m", "doe", "run", str(study), "--out", str(out),
                             "--quiet", "--workers", "2"], cwd=tmp_path, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    db = out / "runs.sqlite"
    try:
        deadline = time.monotonic() + 120
        while stored_runs(db) < 100 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        assert proc.poll() is None, "the campaign finished before it could be killed"
        # the live run holds the folder: a second one is refused, in one line
        assert main(["run", str(study), "--out", str(out), "--quiet"]) == 2
        err = capsys.readouterr().err
        assert "another doe run" in err and f"pid {proc.pid}" in err
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    before = stored_runs(db)
    assert 100 <= before < 1000
    assert not (out / "results.csv").exists()

    s = run_study(study, out=out, workers=2, report=False)
    assert s.runs_total == 1000 and s.runs_simulated == 1000 - before
    con = sqlite3.connect(db)
    assert con.execute("SELECT COUNT(*), COUNT(DISTINCT key) FROM runs").fetchone() == (1000, 1000)
    con.close()

    # other chunking, other thread count; the campaign alone (its tables are what is compared)
    run_campaign(study, out=ref, workers=1, batch_size=97)
    assert (out / "results.csv").read_bytes() == (ref / "results.csv").read_bytes()
    lines = (out / "results.csv").read_text().splitlines()
    assert len(lines) == 1001 and len({ln.split(",")[0] for ln in lines[1:]}) == 1000
    assert run_study(study, out=out, report=False).runs_simulated == 0
