"""Fixtures of the limit and refinement tests: the closed-form backend as model "refine_fake"."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))


@pytest.fixture(autouse=True)
def refine_model(monkeypatch):
    from sim_backend import registry

    monkeypatch.setitem(registry.BACKENDS, "refine_fake", "refine_backend:RefineBackend")
