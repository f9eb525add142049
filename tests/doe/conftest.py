"""The DOE engine tests run with the fake model registered (the fixtures are in tests/conftest.py)."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _fake_model(fake_model):
    """Every test here runs with the fake model registered."""
