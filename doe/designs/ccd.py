"""Central composite designs (``[design] type = "ccd"``), made by pyDOE3 ``ccdesign``.

For k factors: 2^k factorial points, centre points and 2k axial points.

``face = "circumscribed"`` (CCC)
    factorial points at +-1 (the ``[low, high]`` box), axial points at +-alpha,
    outside the box when alpha > 1.
``face = "inscribed"`` (CCI)
    the CCC divided by alpha: axial points at +-1, factorial points at +-1/alpha;
    nothing leaves the box. Use it when low/high are true limits.
``face = "faced"`` (CCF)
    axial points at the centres of the box's faces (alpha = 1); three levels.
``alpha = "rotatable"`` (default)
    alpha = (2^k)^(1/4) (1.6818 for k = 3): prediction variance depends only on
    the distance from the centre.
``alpha = "orthogonal"``
    pyDOE3's meaning, which is alpha for *orthogonal blocking* (factorial and
    axial blocks orthogonal to the block effect):
    alpha = sqrt(k (1 + n_a0 / (2k)) / (1 + n_f0 / 2^k)), with n_f0 and n_a0 the
    centre points of the factorial and axial blocks (``center``). It is not the
    "orthogonal quadratic" alpha of Myers & Montgomery. No block column is
    written; the centre-point split only changes alpha.
``alpha = <number>``
    axial distance in coded units of the circumscribed design; pyDOE3 accepts
    no number, so the CCC is built with pyDOE3 and its axial rows are rescaled
    to +-alpha (inscribed: the result is then divided by alpha). Faced requires
    alpha = 1.
``center = n`` or ``[n_f0, n_a0]``
    centre points; an integer puts them all in the factorial block.
``blocks = 2``
    two blocks: block 1 the factorial points with their ``n_f0`` centre points,
    block 2 the axial points with their ``n_a0`` (pyDOE3's two halves); a
    ``block`` column is written and fitted as a categorical effect. With
    ``alpha = "orthogonal"`` the block effect is orthogonal to the quadratic.

Row order is pyDOE3's: factorial points, factorial-block centres, axial pairs,
axial-block centres. Runs are numbered 1..N in that order (``run_id``).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from doe.designs._base import DesignType, Option

TITLE = "a CCD"
MIN_FACTORS = 2
FACES = ("circumscribed", "inscribed", "faced")
ALPHAS = ("rotatable", "orthogonal")

OPTIONS = (
    Option("face", "string", "circumscribed", FACES,
           "circumscribed: axial points at +-alpha; inscribed: the CCC divided by alpha; "
           "faced: axial points on the face centres (alpha = 1)"),
    Option("alpha", "'rotatable', 'orthogonal' or a number > 0", None, ALPHAS,
           "axial distance; None: rotatable, (2^k)^(1/4) (faced: 1); 'orthogonal' is "
           "pyDOE3's orthogonal-blocking alpha"),
    Option("center", "integer >= 0, or [factorial, axial]", (1, 0), (),
           "centre points; an integer puts them all in the factorial block"),
    Option("blocks", "1 or 2", None, (),
           "2: a factorial block and an axial block, each with its centre points (1 or none: unblocked)"),
)


def read(t, k: int) -> dict[str, Any]:
    """Validate the ``[design]`` table of a CCD; see :mod:`doe.designs._base`."""
    face = t.choice("face", FACES, OPTIONS[0].default)
    alpha = t.data.get("alpha")
    if alpha is not None:
        if isinstance(alpha, str):
            if alpha not in ALPHAS:
                raise t.error("alpha", f"found {alpha!r}; allowed: 'rotatable', "
                                       "'orthogonal' or a number > 0")
        elif isinstance(alpha, bool) or not isinstance(alpha, (int, float)) \
                or not math.isfinite(alpha) or alpha <= 0:
            raise t.error("alpha", f"found {alpha!r}; allowed: 'rotatable', "
                                   "'orthogonal' or a number > 0")
        else:
            alpha = float(alpha)
        if face == "faced" and alpha != 1.0:
            raise t.error("alpha", f"found {alpha!r}; a face-centred CCD has alpha = 1 "
                                   "(leave alpha out, or use face = 'circumscribed')")
    return {"face": face, "alpha": alpha, "center": read_center(t, pair=True), "blocks": _blocks(t)}


def _blocks(t) -> int | None:
    """``blocks``: 1 (none) or 2 (factorial block + axial block, pyDOE3's two halves)."""
    b = t.int("blocks", None, minimum=1)
    if b is not None and b > 2:
        raise t.error("blocks", f"found {b}; allowed 1 or 2 (the factorial points with the first "
                                "centre count, the axial points with the second)")
    return None if b in (None, 1) else b


def blocks_of(options: Mapping[str, Any], k: int) -> np.ndarray | None:
    """Block (1 or 2) of each run in pyDOE3's row order, or None when unblocked."""
    if not options.get("blocks"):
        return None
    nf0, na0 = options["center"]
    return np.array([1] * (2**k + nf0) + [2] * (2 * k + na0), dtype=int)


def read_center(t, pair: bool) -> tuple[int, int]:
    """``center``: an integer >= 0 (all in the factorial block), or ``[n_f0, n_a0]`` if ``pair``."""
    c = t.data.get("center", 1)
    bad = t.error("center", f"expected an integer >= 0{' or [factorial, axial]' if pair else ''}, "
                            f"found {c!r}")
    if isinstance(c, list) and pair:
        if len(c) != 2 or any(isinstance(x, bool) or not isinstance(x, int) or x < 0 for x in c):
            raise bad
        return (c[0], c[1])
    if isinstance(c, bool) or not isinstance(c, int) or c < 0:
        raise bad
    return (c, 0)


def alpha_of(options: Mapping[str, Any], k: int) -> float:
    """Axial distance alpha in the circumscribed frame (1 for faced).

    Parameters
    ----------
    options : mapping
        ``face``, ``alpha``, ``center`` of the design.
    k : int
        Number of factors.
    """
    if options["face"] == "faced":
        return 1.0
    alpha = options["alpha"] if options["alpha"] is not None else "rotatable"
    if alpha == "rotatable":
        return float((2.0**k) ** 0.25)
    if alpha == "orthogonal":
        nf0, na0 = options["center"]
        return float(np.sqrt(k * (1 + na0 / (2.0 * k)) / (1 + nf0 / 2.0**k)))
    return float(alpha)


def coded(options: Mapping[str, Any], k: int, seed: int) -> np.ndarray:
    """The CCD in coded units, pyDOE3's row order."""
    import pyDOE3

    face, alpha, center = options["face"], options["alpha"], options["center"]
    if face != "faced" and isinstance(alpha, float):
        m = pyDOE3.ccdesign(k, center=center, alpha="rotatable", face="circumscribed")
        axial = np.count_nonzero(m, axis=1) == 1
        # pyDOE3's axial rows hold +-(2^k)^(1/4) in one column: rescale to +-alpha
        m[axial] = np.sign(m[axial]) * alpha
        if face == "inscribed":
            m = m / alpha
        return m
    # faced ignores alpha (it is 1); a numeric 1.0 must not reach pyDOE3
    return pyDOE3.ccdesign(k, center=center, alpha=alpha if isinstance(alpha, str) else "rotatable",
                           face=face)


def runs(options: Mapping[str, Any], k: int) -> int:
    """2^k factorial points, 2k axial points and the centre points of both blocks."""
    nf0, na0 = options["center"]
    return 2**k + 2 * k + nf0 + na0


def domain_advice(options: Mapping[str, Any]) -> str | None:
    """A circumscribed CCD's axial points are what usually leaves the domain."""
    if options["face"] == "circumscribed":
        return ("; the axial points of a circumscribed CCD lie outside [low, high]: use "
                "face = \"faced\" or face = \"inscribed\", or narrow the range")
    return None


DESIGN = DesignType(TITLE, MIN_FACTORS, OPTIONS, read, coded, runs=runs, blocks_of=blocks_of,
                    domain_advice=domain_advice)
