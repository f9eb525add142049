"""Fixtures of the hardening tests: the DOE tests' fake backend, and a small disk."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

DOE_TESTS = Path(__file__).resolve().parents[1] / "doe"
if str(DOE_TESTS) not in sys.path:
    sys.path.insert(0, str(DOE_TESTS))

from doe_cases import FAKE_STUDY  # noqa: E402


@pytest.fixture(autouse=True)
def fake_model(monkeypatch):
    """Register the fake backend as model "fake_hobm" (see tests/doe/fakebackend.py)."""
    from sim_backend import registry

    monkeypatch.setitem(registry.BACKENDS, "fake_hobm", "fakebackend:FakeBackend")


@pytest.fixture
def write_study(tmp_path):
    """Write FAKE_STUDY (or ``text``) with ``replace`` pairs applied into tmp_path."""

    def _write(text: str | None = None, name: str = "study.toml", replace=()) -> Path:
        body = FAKE_STUDY if text is None else text
        for old, new in replace:
            if old not in body:
                raise KeyError(old)
            body = body.replace(old, new)
        p = tmp_path / name
        p.write_text(body)
        return p

    return _write


@pytest.fixture
def small_disk(tmp_path):
    """A 64 KiB tmpfs, a real full disk (ENOSPC); skipped where mounting is not permitted."""
    mnt = tmp_path / "small_disk"
    mnt.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)],
                       capture_output=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.decode().strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)
