"""The simulation models a study can name in ``[study] model``: name -> ``"module:Class"``.

The same shape as ``doe``'s registries (:class:`doe.registry.Registry`): a
model is imported when first asked for (a study of one model never imports
another's code), and an unknown name is refused in one line listing the
registered names, the closest first. Registering a model is one line in
:data:`BACKENDS`.
"""

from __future__ import annotations

import difflib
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
    except (KeyError, TypeError):
        close = difflib.get_close_matches(str(name), names(), n=3, cutoff=0.6)
        hint = f"did you mean {' or '.join(repr(c) for c in close)}? " if close else ""
        raise ParameterError(f"unknown model {name!r}; {hint}allowed: {', '.join(repr(n) for n in names())}"
                             ) from None
    module, cls = target.split(":")
    return getattr(importlib.import_module(module), cls)()
