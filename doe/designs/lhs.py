"""Latin hypercubes inside ``[low, high]`` (``[design] type = "lhs"``), made by pyDOE3 ``lhs``."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from doe.designs._base import DesignType, Option

TITLE = "an LHS design"
MIN_FACTORS = 1
#: pyDOE3 ``lhs`` criteria (None: plain random Latin hypercube)
CRITERIA = ("center", "maximin", "centermaximin", "correlation", "lhsmu")

OPTIONS = (
    Option("runs", "integer >= 2", None, (), "number of points", required=True),
    Option("seed", "integer >= 0", None, (), "seed of pyDOE3 lhs; None: the study's [study] seed"),
    Option("criterion", "string", None, CRITERIA, "pyDOE3 lhs criterion; None: random LHS"),
)


def read(t, k: int) -> dict[str, Any]:
    """Validate the ``[design]`` table of an LHS design."""
    runs = t.int("runs", None, minimum=2)
    if runs is None:
        raise t.error("runs", "missing required key for an LHS design")
    return {"runs": runs, "seed": t.int("seed", None, minimum=0),
            "criterion": t.choice("criterion", CRITERIA, None)}


def runs(options: Mapping[str, Any], k: int) -> int:
    """The ``runs`` asked for."""
    return options["runs"]


def coded(options: Mapping[str, Any], k: int, seed: int) -> np.ndarray:
    """The Latin hypercube in coded units; its own ``seed`` wins over the study's."""
    import pyDOE3

    s = options["seed"] if options["seed"] is not None else seed
    unit = pyDOE3.lhs(k, samples=options["runs"], criterion=options["criterion"], seed=s)
    return 2.0 * unit - 1.0


DESIGN = DesignType(TITLE, MIN_FACTORS, OPTIONS, read, coded, runs=runs)
