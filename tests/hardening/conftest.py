"""Fixtures of the hardening tests: the fake model registered (tests/conftest.py), and a small disk."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

@pytest.fixture(autouse=True)
def _fake_model(fake_model):
    """Every test here runs with the fake model registered."""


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
