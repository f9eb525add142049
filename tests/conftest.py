"""Fixtures every test folder may use: the fake model (tests/doe/fakebackend.py) and the study writer.

The whole session uses a cache folder of its own (``HOBM_DOE_CACHE_DIR``), never the user's.

The fake model is registered as ``"fake_hobm"`` by the :func:`fake_model`
fixture (autouse in the folders whose studies name it); :func:`write_study`
writes ``tests/doe/doe_cases.FAKE_STUDY``, or any text, with replacements.
"""

from __future__ import annotations

import atexit
import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

# the suite never reads or writes the user's own cache (~/.cache/hobm-doe, doe.folder.cache): one
# folder of its own for the whole session, set before any test or subprocess can look (each xdist
# worker imports this file, and gets its own)
_TEST_CACHE = tempfile.mkdtemp(prefix="hobm-doe-test-cache-")
os.environ["HOBM_DOE_CACHE_DIR"] = _TEST_CACHE
atexit.register(shutil.rmtree, _TEST_CACHE, True)

# one BLAS thread in every test worker and every command it starts, as `doe` itself runs its
# arithmetic (doe.execution.one_blas_thread): the suite runs a worker per core, where a threaded
# BLAS in each would spin against the other's; set before the tests import NumPy, and kept
# for the libraries already loaded
from doe.execution import BLAS_THREAD_VARIABLES, FIGURE_WORKERS_VARIABLE  # noqa: E402 - imports no NumPy

for _name in BLAS_THREAD_VARIABLES:
    os.environ.setdefault(_name, "1")
# and for the same reason the report's figures are saved in the drawing process
# (doe.execution.figure_workers): a pool of a process per core in each test worker would fork
# and pickle against the other worker for nothing; tests/report/test_parallel_saves.py builds
# with the pool and holds its files to these
os.environ.setdefault(FIGURE_WORKERS_VARIABLE, "1")
if "numpy" in sys.modules:
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")


@pytest.fixture(scope="session", autouse=True)
def _own_cache_folder():
    """Keep ``HOBM_DOE_CACHE_DIR`` on the session's folder (whatever a test set and left)."""
    os.environ["HOBM_DOE_CACHE_DIR"] = _TEST_CACHE
    yield

DOE_TESTS = Path(__file__).resolve().parent / "doe"
if str(DOE_TESTS) not in sys.path:
    sys.path.insert(0, str(DOE_TESTS))

from doe_cases import FAKE_STUDY  # noqa: E402


@pytest.fixture
def fake_model(monkeypatch):
    """Register the fake model as ``"fake_hobm"`` for the test."""
    from sim_backend import registry

    monkeypatch.setitem(registry.BACKENDS, "fake_hobm", "fakebackend:FakeBackend")


@pytest.fixture
def write_study(tmp_path):
    """Write a study file (``text``, or FAKE_STUDY) with ``replace`` pairs applied into tmp_path."""

    def _write(text: str | None = None, name: str = "study.toml", replace=()) -> Path:
        body = FAKE_STUDY if text is None else text
        for old, new in replace:
            if old not in body:
                raise KeyError(old)  # a test typo, not a user mistake
            body = body.replace(old, new)
        p = tmp_path / name
        p.write_text(body)
        return p

    return _write
