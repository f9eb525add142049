"""Surrogates of a simulated response: fitting, diagnostics, persistence and inversion.

>>> import surrogate
>>> rs = surrogate.fit(table, ["friction", "mass", "acceleration"], "peak_force",
...                    coding=ranges, target=120.0, solve="acceleration")  # doctest: +SKIP
>>> rs.limit("acceleration", target=120.0, friction=10.0, mass=30.0)  # doctest: +SKIP
>>> rs.save("surrogate.json"); surrogate.load("surrogate.json")      # doctest: +SKIP

Kinds (:data:`KINDS`): ``"quadratic"`` (the paper's response surface, default)
``"gp"`` (Gaussian-process kriging) and ``"maximum"`` (the largest of surrogates of
component responses a model declares the response the maximum of), behind one interface, :class:`Surrogate`.
See ``docs/surrogate.md`` for the JSON format and the inversion statuses
(:data:`STATUS_TEXT`). Importing this package loads neither statsmodels' plotting,
scikit-learn, MuJoCo, matplotlib nor ``doe``.
"""

from surrogate._persistence import FORMAT_NAME, FORMAT_VERSION, load
from surrogate.base import GRID_LEVELS, Question, Surrogate, SurrogateInfo
from surrogate.gp import GaussianProcessSurrogate
from surrogate.maximum import MaximumSurrogate
from surrogate.inversion import STATUS_TEXT
from surrogate.results import IntervalResult, LimitResult, OptimumResult, Query, WindowResult
from surrogate.kinds import KINDS, fit
from surrogate.multi import Constraint, Desirability, constrained_limit, desirability, overlay
from surrogate.surface import ADEQUACY_THRESHOLDS, QuadraticFit, ResponseSurface

__all__ = [
    "fit",
    "load",
    "KINDS",
    "Surrogate",
    "SurrogateInfo",
    "Question",
    "ResponseSurface",
    "QuadraticFit",
    "GaussianProcessSurrogate",
    "MaximumSurrogate",
    "LimitResult",
    "IntervalResult",
    "WindowResult",
    "OptimumResult",
    "Query",
    "STATUS_TEXT",
    "ADEQUACY_THRESHOLDS",
    "GRID_LEVELS",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "overlay",
    "constrained_limit",
    "desirability",
    "Constraint",
    "Desirability",
]
