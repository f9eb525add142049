"""Design matrices in coded units, the one coded -> natural mapping, and the domain check.

Coded units put each factor's ``low`` at -1 and ``high`` at +1
(``x = (natural - centre) / half_range``). Every design is made in coded units
by pyDOE3 and mapped to natural units only by :func:`to_natural`.

CCD options (``[design] type = "ccd"``), for k factors:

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

Row order is pyDOE3's: factorial points, factorial-block centres, axial pairs,
axial-block centres. Runs are numbered 1..N in that order (``run_id``).
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from doe.errors import DesignError


def ccd_alpha(spec, k: int) -> float:
    """Axial distance alpha of a CCD in the circumscribed frame (1 for faced).

    Parameters
    ----------
    spec : DesignSpec
    k : int
        Number of factors.
    """
    if spec.face == "faced":
        return 1.0
    alpha = spec.alpha if spec.alpha is not None else "rotatable"
    if alpha == "rotatable":
        return float((2.0**k) ** 0.25)
    if alpha == "orthogonal":
        nf0, na0 = spec.center
        return float(np.sqrt(k * (1 + na0 / (2.0 * k)) / (1 + nf0 / 2.0**k)))
    return float(alpha)


def make_design(spec, factors: Sequence, seed: int = 0) -> pd.DataFrame:
    """Make the design matrix in coded units.

    Parameters
    ----------
    spec : DesignSpec
        The study's ``[design]``.
    factors : sequence of Factor
        Factor names give the columns, in this order.
    seed : int
        The study seed (used by LHS when ``spec.seed`` is None).

    Returns
    -------
    DataFrame of shape (n_runs, n_factors)
        Coded values, columns named after the factors, index 0..n_runs-1.
    """
    import pyDOE3

    k = len(factors)
    names = [f.name for f in factors]
    if spec.type == "ccd":
        if spec.face != "faced" and isinstance(spec.alpha, float):
            m = pyDOE3.ccdesign(k, center=spec.center, alpha="rotatable", face="circumscribed")
            axial = np.count_nonzero(m, axis=1) == 1
            # pyDOE3's axial rows hold +-(2^k)^(1/4) in one column: rescale to +-alpha
            m[axial] = np.sign(m[axial]) * spec.alpha
            if spec.face == "inscribed":
                m = m / spec.alpha
        else:
            # faced ignores alpha (it is 1); a numeric 1.0 must not reach pyDOE3
            alpha = spec.alpha if isinstance(spec.alpha, str) else "rotatable"
            m = pyDOE3.ccdesign(k, center=spec.center, alpha=alpha, face=spec.face)
    elif spec.type == "box-behnken":
        m = pyDOE3.bbdesign(k, center=spec.center[0])
    elif spec.type == "full-factorial":
        idx = pyDOE3.fullfact(list(spec.levels))
        m = -1.0 + 2.0 * idx / (np.asarray(spec.levels, dtype=float) - 1.0)
    elif spec.type == "lhs":
        s = spec.seed if spec.seed is not None else seed
        unit = pyDOE3.lhs(k, samples=spec.runs, criterion=spec.criterion, seed=s)
        m = 2.0 * unit - 1.0
    else:  # load_study refuses these; a programming error if reached
        raise DesignError(f"unknown design type {spec.type!r}")
    # -0.0 from scaling prints as "-0.0" in CSV: normalise for clean, stable tables
    m = np.asarray(m, dtype=float) + 0.0
    return pd.DataFrame(m, columns=names)


def design_blocks(spec, k: int) -> np.ndarray | None:
    """Block of each run of a blocked CCD (``[design] blocks = 2``), else None.

    pyDOE3's ``ccdesign`` lists the 2^k factorial points, ``center[0]`` centre
    points, the 2k axial points and ``center[1]`` centre points: block 1 is the
    first two groups, block 2 the last two. With ``alpha = "orthogonal"`` (the
    axial distance of Box and Hunter's orthogonal-blocking condition) the block
    effect is orthogonal to every term of the quadratic.
    """
    if spec.type != "ccd" or not spec.blocks:
        return None
    nf0, na0 = spec.center
    first = 2**k + nf0
    return np.array([1] * first + [2] * (2 * k + na0), dtype=int)


def to_natural(coded: pd.DataFrame, factors: Sequence) -> pd.DataFrame:
    """Map coded values to natural units: ``centre + x * half_range`` (the one place).

    Parameters
    ----------
    coded : DataFrame of shape (n_runs, n_factors)
        Columns named after the factors.
    factors : sequence of Factor

    Returns
    -------
    DataFrame of shape (n_runs, n_factors)
        Natural values, same columns and index.
    """
    out = pd.DataFrame(index=coded.index)
    for f in factors:
        x = coded[f.name].to_numpy(dtype=float)
        # the levels users typed come out exactly (0.6, not 0.6000000000000001)
        out[f.name] = np.where(x == -1.0, f.low, np.where(x == 1.0, f.high, f.center + x * f.half_range))
    return out


def check_domain(natural: pd.DataFrame, factors: Sequence, parameters: Mapping[str, Any],
                 spec=None, path=None) -> None:
    """Refuse design points outside the physical domain, before anything runs.

    The domain of a factor is its declared ``bounds`` if any, else the model
    parameter's own domain (e.g. friction >= 0, mass >= 0, acceleration > 0).

    Parameters
    ----------
    natural : DataFrame of shape (n_runs, n_factors)
    factors : sequence of Factor
    parameters : mapping of str to Parameter
        The backend's parameters.
    spec : DesignSpec, optional
        For the advice in the message.
    path : str or Path, optional
        The study file, named in the message.

    Raises
    ------
    DesignError
        Naming the factor, the offending value and run, the domain, and
        suggesting a face-centred or inscribed design.
    """
    for f in factors:
        p = parameters[f.parameter]
        values = natural[f.name].to_numpy(dtype=float)
        if f.bounds is not None:
            lo, hi = f.bounds
            bad = ~((values >= lo) & (values <= hi))
            allowed = f"the declared bounds [{lo:g}, {hi:g}] {f.units}"
        else:
            bad = ~np.array([p.contains(float(v)) for v in values], dtype=bool)
            allowed = p.allowed()
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            worst = values[bad][np.argmax(np.abs(values[bad] - f.center))]
            where = f"{path}: " if path is not None else ""
            advice = ""
            if spec is not None and spec.type == "ccd" and spec.face == "circumscribed":
                advice = ("; the axial points of a circumscribed CCD lie outside [low, high]: use "
                          "face = \"faced\" or face = \"inscribed\", or narrow the range")
            elif spec is not None:
                advice = "; narrow the range (or use a face-centred or inscribed CCD)"
            raise DesignError(
                f"{where}[design]: run {i + 1} puts {f.name} at {values[i]:g} "
                f"({int(bad.sum())} point(s), down to {worst:g}) outside its physical domain, "
                f"allowed {allowed}{advice}"
            )


def design_table(coded: pd.DataFrame, factors: Sequence, blocks=None) -> pd.DataFrame:
    """The ``design.csv`` table: run_id, natural factors, then ``<name>_coded``.

    Parameters
    ----------
    coded : DataFrame of shape (n_runs, n_factors)
    factors : sequence of Factor
    blocks : array of int, optional
        :func:`design_blocks`; a last column ``block`` only when given.
    """
    natural = to_natural(coded, factors)
    table = pd.DataFrame({"run_id": np.arange(1, len(coded) + 1)})
    for f in factors:
        table[f.name] = natural[f.name].to_numpy()
    for f in factors:
        table[f"{f.name}_coded"] = coded[f.name].to_numpy()
    if blocks is not None:
        table["block"] = np.asarray(blocks, dtype=int)
    return table


def validation_points(factors: Sequence, n: int, seed: int) -> pd.DataFrame:
    """A seeded Latin hypercube of ``n`` points inside the design region [low, high].

    The seed is offset from the study seed so that, for an LHS study, the
    validation set is not the design itself.

    Returns
    -------
    DataFrame of shape (n, n_factors)
        Natural values.
    """
    import pyDOE3

    if n == 0:
        return pd.DataFrame(columns=[f.name for f in factors], dtype=float)
    unit = pyDOE3.lhs(len(factors), samples=n, seed=np.random.default_rng([seed, 0x5A11D]))
    coded = pd.DataFrame(2.0 * unit - 1.0, columns=[f.name for f in factors])
    return to_natural(coded, factors)


def points_for_backend(natural: pd.DataFrame, factors: Sequence) -> list[dict[str, float]]:
    """Rows of natural values as ``{parameter: value}`` dicts for ``Backend.run_batch``."""
    cols = [natural[f.name].to_numpy(dtype=float) for f in factors]
    return [{f.parameter: float(c[i]) for f, c in zip(factors, cols)} for i in range(len(natural))]
