"""What a fresh ``doe run`` imports: what it needs, not more (benchmarks/bench_end_to_end.py's import replay).

A small study of the real cable-lift model (its campaign, fit, workspace maps and
report) is run by ``python -m doe`` in a fresh interpreter, which then lists
``sys.modules``. MuJoCo must be there (the check is not vacuous) and the
modules the run never uses must not: MuJoCo's GLFW rendering context (no
command renders).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from real_study import CRASH_STUDY

REPO = Path(__file__).resolve().parents[2]

#: modules no ``doe run`` uses; importing them costs start-up time and nothing else
NOT_IMPORTED = ("glfw", "mujoco.glfw", "mujoco.egl", "mujoco.osmesa", "pycparser")

#: run ``python -m doe ARGS`` here and write the modules it had loaded to $MODULES_OUT
DRIVER = """\
import json, os, runpy, sys
sys.argv = ["doe", *sys.argv[1:]]
try:
    runpy.run_module("doe", run_name="__main__")
except SystemExit as exc:
    code = exc.code
else:
    code = 0
with open(os.environ["MODULES_OUT"], "w") as f:
    json.dump({"rc": code, "modules": sorted(sys.modules)}, f)
"""


def test_a_fresh_run_imports_mujoco_without_its_rendering_context(tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(CRASH_STUDY.format(levels=3).replace("fit = false", 'fit = true\nmodel = "first-order"'))
    listing = tmp_path / "modules.json"
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}  # as a user's shell has it
    env.update(PYTHONPATH=str(REPO), MODULES_OUT=str(listing))
    p = subprocess.run([sys.executable, "-c", DRIVER, "run", str(study), "--out", str(tmp_path / "out"), "--quiet"],
                       cwd=REPO, env=env, capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr
    got = json.loads(listing.read_text())
    assert got["rc"] == 0
    modules = set(got["modules"])
    assert {"mujoco", "matplotlib", "surrogate"} <= modules  # it did simulate, fit and draw
    assert (tmp_path / "out" / "workspace" / "workspace_top.png").is_file()
    assert not modules & set(NOT_IMPORTED), sorted(modules & set(NOT_IMPORTED))
