"""The simulation models a study can name in ``[study] model``.

Backends are imported lazily: naming one costs nothing until it is used, and a
study of one model never imports another's code.
"""

from __future__ import annotations

import importlib

from sim_backend.errors import ParameterError

#: the model of a study whose ``[study]`` names none
DEFAULT_MODEL = "cable_lift_hobm"

#: study name of each model -> "module:class"
BACKENDS: dict[str, str] = {
    "cable_lift_hobm": "sim_backend.cable_lift:CableLiftBackend",
    "coupled_lwr": "sim_backend.coupled:CoupledBackend",
    "cable_lift_lwr": "sim_backend.cable_lift_lwr:CableLiftLwrBackend",
}


def names() -> list[str]:
    """The model names a study may use, sorted."""
    return sorted(BACKENDS)


def get_backend(name: str):
    """Return a fresh instance of the backend registered as ``name``.

    Raises
    ------
    ParameterError
        If no model of that name is registered; the message lists those that are.
    """
    try:
        target = BACKENDS[name]
    except KeyError:
        raise ParameterError(
            f"unknown model {name!r}; allowed: {', '.join(repr(n) for n in names())}"
        ) from None
    module, cls = target.split(":")
    return getattr(importlib.import_module(module), cls)()
