"""Full-factorial grids of natural points over factors' design ranges (limit checks, refinement).

Kept free of numpy at import: the study loader, which a rerun of a finished
folder runs without numpy (:mod:`doe.rerun`), names the default grid.
"""

from __future__ import annotations

#: levels of each other factor in the default limit-check and refinement grids
GRID_LEVELS = 5
#: most points a limit-check or refinement grid may have: each is a root search on the simulator
#: (about 7 runs), as [refine] verify's fresh points are (doe.study.refine_table.MAX_VERIFY)
MAX_GRID_POINTS = 10_000


def grid_size(factors, levels: int | tuple[int, ...] = GRID_LEVELS) -> int:
    """How many points :func:`grid_points` makes, counted without making them."""
    import math

    factors = list(factors)
    if not factors:
        return 0
    if isinstance(levels, int):
        levels = (levels,) * len(factors)
    return math.prod(levels)


def grid_points(factors, levels: int | tuple[int, ...] = GRID_LEVELS) -> tuple[dict[str, float], ...]:
    """Full-factorial grid over the design ranges of ``factors`` (first factor slowest).

    Parameters
    ----------
    factors : sequence of Factor
    levels : int or tuple of int
        Evenly spaced levels from ``low`` to ``high`` (ends included), per factor.

    Returns
    -------
    tuple of dict
        Factor name -> natural value; empty when ``factors`` is.
    """
    import itertools

    import numpy as np

    factors = list(factors)
    if not factors:
        return ()
    if isinstance(levels, int):
        levels = (levels,) * len(factors)
    axes = [[float(v) for v in np.linspace(f.low, f.high, n)] for f, n in zip(factors, levels)]
    return tuple({f.name: v for f, v in zip(factors, combo)} for combo in itertools.product(*axes))
