"""The hobm-doe version, read once from the installed distribution's metadata.

The single source is ``pyproject.toml``; every package (``doe``, ``surrogate``,
``sim_backend``) reads it from here without importing ``doe``.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__: str = version("hobm-doe")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"
