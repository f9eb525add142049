"""Design matrices in coded units, the one coded -> natural mapping, and the domain check.

Coded units put each factor's ``low`` at -1 and ``high`` at +1
(``x = (natural - centre) / half_range``). Every design is made in coded units
by its plug-in in :mod:`doe.designs` (with pyDOE3) and mapped to natural units
only by :func:`to_natural`. Runs are numbered 1..N in the plug-in's row order
(``run_id``).
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from doe.errors import DesignError


def make_design(spec, factors: Sequence, seed: int = 0) -> pd.DataFrame:
    """Make the design matrix in coded units.

    Parameters
    ----------
    spec : DesignSpec
        The study's ``[design]``.
    factors : sequence of Factor
        Factor names give the columns, in this order.
    seed : int
        The study seed (an LHS design without its own seed uses it).

    Returns
    -------
    DataFrame of shape (n_runs, n_factors)
        Coded values, columns named after the factors, index 0..n_runs-1.
    """
    from doe.designs import get_design

    m = get_design(spec.type).coded(spec.options, len(factors), seed)
    # -0.0 from scaling prints as "-0.0" in CSV: normalise for clean, stable tables
    m = np.asarray(m, dtype=float) + 0.0
    return pd.DataFrame(m, columns=[f.name for f in factors])


def design_blocks(spec, k: int) -> np.ndarray | None:
    """Block of each run of a blocked design (a plug-in's ``blocks_of``), else None.

    For a CCD with ``[design] blocks = 2``: pyDOE3's ``ccdesign`` lists the 2^k
    factorial points, ``center[0]`` centre points, the 2k axial points and
    ``center[1]`` centre points; block 1 is the first two groups, block 2 the
    last two (:func:`doe.designs.ccd.blocks_of`).
    """
    from doe.designs import get_design

    blocks_of = get_design(spec.type).blocks_of
    return blocks_of(spec.options, k) if blocks_of is not None else None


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
        The model's parameters.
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
            raise DesignError(
                f"{where}[design]: run {i + 1} puts {f.name} at {values[i]:g} "
                f"({int(bad.sum())} point(s), down to {worst:g}) outside its physical domain, "
                f"allowed {allowed}{_domain_advice(spec)}"
            )


def _domain_advice(spec) -> str:
    """The design's own advice on leaving the domain (a plug-in's ``domain_advice``), or the generic one."""
    if spec is None:
        return ""
    from doe.designs import get_design

    domain_advice = get_design(spec.type).domain_advice
    advice = domain_advice(spec.options) if domain_advice is not None else None
    return advice if advice is not None else "; narrow the range (or use a face-centred or inscribed CCD)"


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


class DesignPoints(Sequence):
    """Runs as ``{parameter: value}`` dicts, each made when asked for from one array of values.

    A list of 10^5 small dicts takes a few hundred bytes a run; the array takes eight
    bytes a value, so a campaign's memory does not grow with its run count by more
    than its design table's. Indexing gives a fresh dict (or, with a slice, a
    ``DesignPoints`` of those rows); it compares equal to a list of the same dicts.
    """

    __slots__ = ("_values", "_names")

    def __init__(self, values: np.ndarray, names: Sequence[str]):
        values = np.asarray(values, dtype=float)
        self._values = values if values.ndim == 2 else values.reshape(-1, len(names))
        self._names = tuple(names)

    def __len__(self) -> int:
        return self._values.shape[0]

    def __getitem__(self, i):
        if isinstance(i, slice):
            return DesignPoints(self._values[i], self._names)
        return dict(zip(self._names, self._values[i].tolist()))

    def __iter__(self):
        names = self._names
        for j in range(0, len(self), 4096):  # a block of rows at a time: never every run's values as floats
            for row in self._values[j:j + 4096].tolist():
                yield dict(zip(names, row))

    def __eq__(self, other) -> bool:
        if isinstance(other, DesignPoints):
            return self._names == other._names and np.array_equal(self._values, other._values)
        if isinstance(other, Sequence):
            return len(other) == len(self) and all(a == b for a, b in zip(self, other))
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"DesignPoints({len(self)} runs of {', '.join(self._names)})"


def points_for_model(natural: pd.DataFrame, factors: Sequence) -> DesignPoints:
    """Rows of natural values as ``{parameter: value}`` dicts for the model's ``run_batch``."""
    values = np.column_stack([natural[f.name].to_numpy(dtype=float) for f in factors]) if len(factors) else \
        np.empty((len(natural), 0))
    return DesignPoints(values, [f.parameter for f in factors])

