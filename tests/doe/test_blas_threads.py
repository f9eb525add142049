"""A campaign and a report run their arithmetic on one BLAS thread, whatever the caller set.

Why (doe.execution.one_blas_thread): on two busy cores a threaded BLAS spins its threads
against the simulations and other processes, and its threaded triangular solves round
differently from the one-thread ones, so the numbers would depend on the machine's core
count. The count is read from the libraries themselves (threadpoolctl), inside the campaign.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from doe_cases import REPO

threadpoolctl = pytest.importorskip("threadpoolctl")


def _blas_threads() -> int:
    return max(i["num_threads"] for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas")


@pytest.mark.usefixtures("fake_model")
def test_the_campaign_and_its_report_see_one_blas_thread_and_the_caller_gets_its_own_back(
        write_study, tmp_path, monkeypatch):
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401

    import doe.campaign.fit as fitting
    import doe.report.build as build
    from doe.pipeline import run_study

    seen = {}
    fit, render = fitting.fit_all, build.render

    def counting_fit(*a, **kw):
        seen["fit"] = _blas_threads()
        return fit(*a, **kw)

    def counting_render(*a, **kw):
        seen["report"] = _blas_threads()
        return render(*a, **kw)

    monkeypatch.setattr(fitting, "fit_all", counting_fit)
    monkeypatch.setattr(build, "render", counting_render)
    study = write_study(replace=[("fit = false", "fit = true")])
    with threadpoolctl.threadpool_limits(limits=2, user_api="blas"):
        assert _blas_threads() == 2  # the caller's count, which a threaded BLAS would use
        run_study(study, out=tmp_path / "out", workers=1)
        assert _blas_threads() == 2
    assert seen == {"fit": 1, "report": 1}


def test_the_command_line_starts_numpy_on_one_thread_unless_the_user_set_a_count():
    code = ("import sys; from doe.cli import main; import os; "
            "sys.argv = ['doe', '--version']\n"
            "try: main()\nexcept SystemExit: pass\n"
            "print(os.environ['OPENBLAS_NUM_THREADS'], os.environ['OMP_NUM_THREADS'])")
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")])
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split()[-2:] == ["1", "1"]
    env["OMP_NUM_THREADS"] = "3"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split()[-2:] == ["1", "3"]
