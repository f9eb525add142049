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
def tmpfs(tmp_path):
    """Mount a tmpfs of a given size (``tmpfs("1m")``): a real full disk (ENOSPC).

    Skipped where mounting is not permitted.
    """
    mounted = []
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")

    def _mount(size: str) -> Path:
        mnt = tmp_path / f"disk{len(mounted)}"
        mnt.mkdir()
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(mnt)],
                           capture_output=True)
        if r.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here: {r.stderr.decode().strip()}")
        mounted.append(mnt)
        return mnt

    yield _mount
    for mnt in mounted:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


@pytest.fixture
def small_disk(tmpfs):
    """A 64 KiB tmpfs."""
    return tmpfs("64k")
