"""Every shell and Python example in README.md and docs/*.md runs as written, self-contained.

Each runs in a temporary folder holding ``studies/`` (the shipped studies) and
``reports/cable_lift_ccd/`` (and ``reports/my_cell/``, the README walkthrough's), a
small prepared results folder shaped like the shipped study's
(tests/report/shipped_folders.py: its design, a surrogate with its question; nothing
simulated), as a user's folder is after the Quick start. Shell examples run under
``bash -e -o pipefail`` with ``doe`` this worktree's ``python -m doe``; Python examples
run in an empty namespace: every name they use they define or import themselves.
Examples marked ``<!-- docs-test: skip (why) -->`` are reported as skipped with their reason.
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
    # the README's walkthrough reads the folder its (skipped) doe run step writes
    shutil.copytree(folder, root / "reports" / "my_cell")
    return root


@pytest.mark.parametrize("example", EXAMPLES, ids=[e.id for e in EXAMPLES])
def test_example_runs(example, workdir, monkeypatch):
    if example.skip:
        pytest.skip(example.skip)
    monkeypatch.chdir(workdir)
    if example.language == "python":
        code = compile(example.code, example.id, "exec")
        exec(code, {})  # noqa: S102 - the documentation's own example, self-contained
        return
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
           "PYTHONWARNINGS": "ignore"}
    script = f'doe() {{ "{sys.executable}" -m doe "$@"; }}\nset -e -o pipefail\n' + example.code
    run = subprocess.run(["bash", "-c", script], cwd=workdir, env=env, capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, f"{example.id} failed:\n{example.code}\nstdout:\n{run.stdout[-2000:]}\n" \
                                f"stderr:\n{run.stderr[-2000:]}"
