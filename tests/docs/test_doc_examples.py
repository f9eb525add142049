"""Every shell and Python example in README.md and docs/*.md runs as written.

Each runs in a temporary folder holding ``studies/`` (the shipped studies) and
``reports/cable_lift_ccd/``, a small prepared results folder shaped like the
shipped study's (tests/report/shipped_folders.py: its design, a surrogate with its
question; nothing simulated). Shell examples run under ``bash -e -o pipefail``
with ``doe`` this worktree's ``python -m doe``; Python examples run in a namespace
that holds the names the prose gives them: ``table`` (results.csv of that
folder), ``held_out``, ``factors``, ``ranges``, ``F`` and ``M`` (friction and
mass arrays), ``blocked`` (R rsm's ChemReact in two blocks) and ``task`` (the
cable-lift study's cooperative task). Examples marked
``<!-- docs-test: skip (why) -->`` are reported as skipped with their reason.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from examples import REPO, examples

sys.path.insert(0, str(REPO / "tests" / "report"))

EXAMPLES = examples()


def test_the_docs_have_examples_and_markers_have_reasons():
    langs = {e.language for e in EXAMPLES}
    assert langs == {"sh", "python"}
    assert all(e.skip is None or e.skip for e in EXAMPLES)
    assert sum(e.skip is None for e in EXAMPLES) >= 5  # most of them run


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    from shipped_folders import shipped_like_folder

    root = tmp_path_factory.mktemp("docs")
    shutil.copytree(REPO / "studies", root / "studies")
    folder = shipped_like_folder("cable_lift_ccd", root / "reports" / "cable_lift_ccd")
    res = pd.read_csv(folder / "results.csv")
    res.iloc[len(res) // 2:].to_csv(folder / "validation.csv", index=False)
    return root


@pytest.fixture(scope="module")
def namespace(workdir):
    from doe.commands.workspace import task_of
    from doe.study import load_study

    res = pd.read_csv(workdir / "reports" / "cable_lift_ccd" / "results.csv")
    study = load_study(workdir / "studies" / "cable_lift_ccd.toml")
    rows = [("B1", 80, 170, 80.5), ("B1", 80, 180, 81.5), ("B1", 90, 170, 82.0), ("B1", 90, 180, 83.5),
            ("B1", 85, 175, 83.9), ("B1", 85, 175, 84.3), ("B1", 85, 175, 84.0), ("B2", 85, 175, 79.7),
            ("B2", 85, 175, 79.8), ("B2", 85, 175, 79.5), ("B2", 92.07, 175, 78.4), ("B2", 77.93, 175, 75.6),
            ("B2", 85, 182.07, 78.5), ("B2", 85, 167.93, 77.0)]
    return {"table": res, "held_out": res.iloc[::3], "factors": study.factor_names,
            "ranges": {f.name: (f.low, f.high) for f in study.factors},
            "F": np.array([20.0, 30.0, 40.0]), "M": np.array([25.0, 30.0, 35.0]),
            "blocked": pd.DataFrame(rows, columns=["Block", "Time", "Temp", "Yield"]),
            "task": task_of(study)}


@pytest.mark.parametrize("example", EXAMPLES, ids=[e.id for e in EXAMPLES])
def test_example_runs(example, workdir, namespace, monkeypatch):
    if example.skip:
        pytest.skip(example.skip)
    monkeypatch.chdir(workdir)
    if example.language == "python":
        code = compile(example.code, example.id, "exec")
        exec(code, dict(namespace))  # noqa: S102 - the documentation's own example
        return
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
           "PYTHONWARNINGS": "ignore"}
    script = f'doe() {{ "{sys.executable}" -m doe "$@"; }}\nset -e -o pipefail\n' + example.code
    run = subprocess.run(["bash", "-c", script], cwd=workdir, env=env, capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, f"{example.id} failed:\n{example.code}\nstdout:\n{run.stdout[-2000:]}\n" \
                                f"stderr:\n{run.stderr[-2000:]}"
