"""Versions of the software a run used (``study.json``'s ``versions``, the report's conditions block)."""

from __future__ import annotations

import platform
from importlib import metadata

#: distributions whose versions change the numbers of a study
DISTRIBUTIONS = ("hobm-doe", "mujoco", "statsmodels", "numpy", "scipy", "pyDOE3")


def software_versions() -> dict[str, str]:
    """``{distribution: version}`` of :data:`DISTRIBUTIONS` and ``python`` (``"not installed"`` when absent)."""
    out = {}
    for name in DISTRIBUTIONS:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    out["python"] = platform.python_version()
    return out
