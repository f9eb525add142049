"""Full factorial designs (``[design] type = "full-factorial"``), made by pyDOE3 ``fullfact``.

Every combination of equally spaced levels from ``low`` (coded -1) to ``high``
(coded +1); the first factor varies fastest (pyDOE3's order).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from doe.designs._base import DesignType, Option

TITLE = "a full factorial design"
MIN_FACTORS = 1

OPTIONS = (
    Option("levels", "integer >= 2, or a list with one per factor", 3, (),
           "equally spaced levels from low to high"),
)


def read(t, k: int) -> dict[str, Any]:
    """Validate the ``[design]`` table of a full factorial; ``levels`` becomes one count per factor."""
    lv = t.data.get("levels", OPTIONS[0].default)
    if isinstance(lv, list):
        if len(lv) != k:
            raise t.error("levels", f"expected one level count per factor ({k}), found {lv!r}")
        levels = lv
    else:
        levels = [lv] * k
    for x in levels:
        if isinstance(x, bool) or not isinstance(x, int) or x < 2:
            raise t.error("levels", f"expected an integer >= 2 (or a list of them), found {lv!r}")
    return {"levels": tuple(levels)}


def runs(options: Mapping[str, Any], k: int) -> int:
    """The product of the level counts."""
    return math.prod(options["levels"])


def coded(options: Mapping[str, Any], k: int, seed: int) -> np.ndarray:
    """The full factorial in coded units, pyDOE3's row order."""
    import pyDOE3

    levels = list(options["levels"])
    idx = pyDOE3.fullfact(levels)
    return -1.0 + 2.0 * idx / (np.asarray(levels, dtype=float) - 1.0)


DESIGN = DesignType(TITLE, MIN_FACTORS, OPTIONS, read, coded, runs=runs)
