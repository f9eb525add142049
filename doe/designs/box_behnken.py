"""Box-Behnken designs (``[design] type = "box-behnken"``), made by pyDOE3 ``bbdesign``.

Edge midpoints of the ``[low, high]`` box (no corners, no axial points), then
the centre points: 12 + n0 runs for k = 3. Row order is pyDOE3's.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from doe.designs._base import DesignType, Option
from doe.designs.ccd import read_center

TITLE = "a Box-Behnken design"
MIN_FACTORS = 3

OPTIONS = (
    Option("center", "integer >= 0", 1, (), "centre points after the edge-midpoint runs"),
)


def read(t, k: int) -> dict[str, Any]:
    """Validate the ``[design]`` table of a Box-Behnken design."""
    return {"center": read_center(t, pair=False)[0]}


def coded(options: Mapping[str, Any], k: int, seed: int) -> np.ndarray:
    """The Box-Behnken design in coded units, pyDOE3's row order."""
    import pyDOE3

    return pyDOE3.bbdesign(k, center=options["center"])


def runs(options: Mapping[str, Any], k: int) -> int:
    """Four edge midpoints per pair of factors, then the centre points."""
    return 2 * k * (k - 1) + options["center"]


DESIGN = DesignType(TITLE, MIN_FACTORS, OPTIONS, read, coded, runs=runs)
