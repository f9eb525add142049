"""Fixtures of the second hardening round: the fake model registered, ``doe`` driven in-process."""

from __future__ import annotations


import pytest

from doe.cli import main


@pytest.fixture(autouse=True)
def _fake_model(fake_model):
    """Every test here runs with the fake model registered."""


@pytest.fixture
def doe(capsys):
    """Run ``doe ARGS`` in-process; return (exit code, stdout, stderr)."""

    def _run(*args) -> tuple[int, str, str]:
        code = main([str(a) for a in args])
        cap = capsys.readouterr()
        return code, cap.out, cap.err

    return _run
