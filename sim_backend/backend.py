"""The values a simulation model declares and returns: :class:`Parameter` and :class:`RunOutcome`.

A model (:class:`sim_backend.model.Model`, the one contract every model
follows) declares each settable parameter as a :class:`Parameter`, with its
default, unit and allowed domain (:func:`resolve_parameters` checks values
against them), and returns one :class:`RunOutcome` per evaluated point. A run
that fails (MuJoCo warning, divergence, a point the trajectory cannot take) is
an outcome with ``status="failed"`` and a reason, never an exception that
stops the batch.

Results must depend only on the point and the prepared model, never on which
other points share the batch or on the thread count, so that campaigns are
bit-for-bit reproducible on any number of workers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from sim_backend.errors import ParameterError


@dataclass(frozen=True)
class Parameter:
    """One settable model parameter.

    Attributes
    ----------
    name : str
        Key used in study files, ``--set`` and Python.
    default : object
        Default value (float, list of floats or str).
    unit : str
        SI unit, e.g. ``"N*m"``, ``"kg"``, ``"m/s^2"``, ``"-"``.
    doc : str
        One line: what it is and where the default comes from.
    low, high : float
        Physical domain (inclusive bounds); ``low_open`` makes the lower bound strict.
    choices : tuple of str, optional
        Allowed values of a text parameter.
    """

    name: str
    default: Any
    unit: str
    doc: str
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    choices: tuple[str, ...] | None = None
    #: "scalar", "vector3", "vector2" or "text"
    kind: str = "scalar"
    #: study-file table the key belongs in: "model" or "trajectory"
    section: str = "model"

    def allowed(self) -> str:
        """Human-readable description of the allowed values."""
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind.startswith("vector"):
            return f"a list of {self.kind[-1]} numbers [{self.unit}]"
        lo = "" if self.low == -math.inf else (f"> {self.low:g}" if self.low_open else f">= {self.low:g}")
        hi = "" if self.high == math.inf else f"<= {self.high:g}"
        rng = " and ".join(s for s in (lo, hi) if s)
        return f"a number{(' ' + rng) if rng else ''} [{self.unit}]"

    def check(self, value: Any, source: str = "parameters") -> Any:
        """Return ``value`` normalised (floats, list of floats, text), or refuse it.

        Raises
        ------
        ParameterError
            ``"<source>: <name> = <value> is not allowed; expected <allowed()>"``.
        """
        detail = f"{self.name} = {value!r} is not allowed; expected {self.allowed()}"
        bad = ParameterError(f"{source}: {detail}", key=self.name, detail=detail)
        if self.kind == "text":
            if not isinstance(value, str) or (self.choices and value not in self.choices):
                raise bad
            return value
        if self.kind.startswith("vector"):
            n = int(self.kind[-1])
            if not (isinstance(value, (list, tuple, np.ndarray)) and len(value) == n and all(_is_number(v) for v in value)):
                raise bad
            return [float(v) for v in value]
        if value is None and self.default is None:  # "derived unless set"
            return None
        if not _is_number(value) or not self.contains(float(value)):
            raise bad
        return float(value)

    def contains(self, value: float) -> bool:
        """Whether a scalar value lies in the physical domain."""
        if not (isinstance(value, (int, float)) and math.isfinite(value)):
            return False
        if self.low_open and value <= self.low:
            return False
        return self.low <= value <= self.high


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and math.isfinite(v)


def resolve_parameters(
    parameters: Mapping[str, Parameter], values: Mapping[str, Any], model: str, source: str = "parameters"
) -> dict[str, Any]:
    """Check every value against its :class:`Parameter` and fill in the defaults.

    Raises
    ------
    ParameterError
        For a name the model does not have (listing those it has) or a value
        outside its parameter's domain.
    """
    out: dict[str, Any] = {}
    for name, value in values.items():
        if name not in parameters:
            raise ParameterError(
                f"{source}: unknown parameter {name!r} of model {model!r}; "
                f"allowed: {', '.join(sorted(parameters))}"
            )
        out[name] = parameters[name].check(value, source)
    for name, p in parameters.items():
        out.setdefault(name, p.default)
    return out


@dataclass(frozen=True)
class RunOutcome:
    """The result of one simulated point.

    Attributes
    ----------
    status : {"done", "failed"}
    responses : dict of str to float
        Response values in SI units (NaN when failed).
    reason : str
        Why the run failed; empty when done.
    steps : int
        Simulation steps taken for this run (for throughput figures).
    """

    status: str
    responses: Mapping[str, float]
    reason: str = ""
    steps: int = 0
    extra: Mapping[str, Any] = field(default_factory=dict)
