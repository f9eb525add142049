"""Full-factorial grids of natural points over factors' design ranges (limit checks, refinement).

Kept free of numpy at import: the study loader, which a rerun of a finished
folder runs without numpy (:mod:`doe.rerun`), names the default grid.
"""

from __future__ import annotations

#: levels of each other factor in the default limit-check and refinement grids
GRID_LEVELS = 5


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
