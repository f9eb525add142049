"""Errors the simulation models raise for a user's mistake.

``sim_backend`` owns its errors and imports nothing from ``doe``: the campaign
engine and the CLI (``doe``) turn every :class:`ModelError` into the one-line
error with exit code 2, naming the study file and key where they know it.
"""

from __future__ import annotations


class ModelError(Exception):
    """Root of every user-facing error of :mod:`sim_backend`."""


class ParameterError(ModelError):
    """A model parameter name or value is not allowed.

    ``key`` names the parameter when one is at fault and ``detail`` is the
    message without where the value came from, so that a study loader can say
    ``study.toml: [trajectory.start]: <detail>`` instead.
    """

    def __init__(self, message: str, key: str | None = None, detail: str | None = None):
        super().__init__(message)
        self.key = key
        self.detail = detail if detail is not None else message


class TrajectoryError(ModelError):
    """A path leaves the HOBM's workspace or passes near one of its singularities."""


class CapabilityError(ModelError):
    """A model was asked for something it does not declare it can do."""
