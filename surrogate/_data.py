"""The training table every kind is fitted to: checked names, numeric columns, coding."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import re

import numpy as np
import pandas as pd

from surrogate._polynomial import to_coded
from surrogate._schema import MAX_MAGNITUDE  # largest |value| a column may hold
from surrogate.base import Question, SurrogateInfo
from surrogate.errors import SurrogateError


@dataclass(frozen=True)
class TrainingData:
    """Complete rows of a results table, ready to fit.

    Attributes
    ----------
    factors : tuple of str
    response : str
    response_unit : str
    coding : dict of str to (float, float)
        Factor -> (low, high) coded -1 / +1; ``coding_source`` says where from.
    units : dict of str to str
        Factor -> unit.
    Z : ndarray, shape (n_runs, n_factors)
        Factor values in natural units; ``coded`` the same in coded units.
    y : ndarray, shape (n_runs,)
        Response [response unit].
    index : Index
        Run labels of the kept rows: the table's ``run_id`` column when it has one
        (results.csv), else its row labels; ``n_dropped`` counts rows with a NaN.
        Diagnostics (``rs.influence``, the summary) name runs by these labels.
    """

    factors: tuple[str, ...]
    response: str
    response_unit: str
    coding: dict
    coding_source: str
    units: dict
    Z: np.ndarray
    coded: np.ndarray
    y: np.ndarray
    index: pd.Index
    n_dropped: int
    #: Name of the block column (``fit(..., block=)``) and each kept run's block label.
    block: str | None = None
    blocks: np.ndarray | None = None

    def info(self, *, created: dict, study_hash: str | None, question: Question | None) -> SurrogateInfo:
        """The :class:`SurrogateInfo` of a surrogate fitted to this table."""
        return SurrogateInfo(
            factors=self.factors, response=self.response, response_unit=self.response_unit,
            coding=self.coding, units=self.units,
            response_range=(float(np.min(self.y)), float(np.max(self.y))),
            coding_source=self.coding_source, study_hash=study_hash, created=created,
            question=question,
        )


def check_names(data, factors, response) -> tuple[list[str], str]:
    if not isinstance(data, pd.DataFrame):
        raise SurrogateError(f"data must be a pandas DataFrame, got {type(data).__name__}")
    if isinstance(factors, str) or not isinstance(factors, Sequence) or not factors:
        raise SurrogateError(f"factors must be a non-empty list of column names, got {factors!r}")
    factors = list(factors)
    if len(set(factors)) != len(factors):
        raise SurrogateError(f"factor names must be unique, got {factors}")
    for f in factors + [response]:
        if f not in data.columns:
            raise SurrogateError(f"column {f!r} not in the data; columns are {list(data.columns)}")
    if response in factors:
        raise SurrogateError(f"the response {response!r} is also listed as a factor")
    return factors, response


def parse_coding(text: str, what: str = "coding") -> dict[str, tuple[float, float]]:
    """``"a=0:10,b=1.5:3"`` (the CLI's ``--coding``) -> ``{"a": (0.0, 10.0), "b": (1.5, 3.0)}``.

    ``what`` names the source in the one-line error (``"--coding"`` for the CLI).
    """
    out: dict[str, tuple[float, float]] = {}
    for item in text.split(","):
        name, sep, rng = item.partition("=")
        lo, sep2, hi = rng.partition(":")
        if not (sep and sep2 and name.strip()):
            raise SurrogateError(f"{what} item {item!r} must look like name=low:high")
        if name.strip() in out:
            raise SurrogateError(f"{what} gives factor {name.strip()!r} twice")
        try:
            out[name.strip()] = (float(lo), float(hi))
        except ValueError:
            raise SurrogateError(f"{what} item {item!r}: low and high must be numbers") from None
        lo_v, hi_v = out[name.strip()]
        if np.isfinite(lo_v) and np.isfinite(hi_v) and not np.isfinite(hi_v - lo_v):
            # every coded value would be 0: the fit's rank error would hide the real mistake
            raise SurrogateError(f"{what} item {item!r}: high - low overflows; give a finite range")
    return out


def check_coding(coding, factors):
    if isinstance(coding, str):
        coding = parse_coding(coding)
    if not isinstance(coding, Mapping):
        raise SurrogateError(f"coding must map factor -> (low, high) or read 'a=lo:hi,b=lo:hi', got {coding!r}")
    unknown = [k for k in coding if k not in factors]
    if unknown:
        raise SurrogateError(f"coding given for unknown factor {unknown[0]!r}; factors are {factors}")
    missing = [f for f in factors if f not in coding]
    if missing:
        raise SurrogateError(f"coding lacks factor {missing[0]!r}; give (low, high) for each of {factors}")
    out = {}
    for f in factors:
        try:
            lo, hi = (float(v) for v in coding[f])
        except (TypeError, ValueError):
            raise SurrogateError(f"coding of {f!r} must be (low, high) numbers, got {coding[f]!r}") from None
        if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
            raise SurrogateError(f"coding of {f!r} needs finite low < high, got ({lo:g}, {hi:g})")
        out[f] = (lo, hi)
    return out


def training_data(data: pd.DataFrame, factors, response: str, *, coding=None, units=None,
                  response_unit: str | None = None, block: str | None = None) -> TrainingData:
    """Checked complete rows of ``data`` (see :func:`surrogate.fit` for the arguments)."""
    factors, response = check_names(data, factors, response)
    units = dict(units or {})
    if response_unit is None:
        # no unit given: the one in the column header ("peak_force [N]"), else none
        m = re.search(r"\[([^\[\]]+)\]\s*$", str(response))
        response_unit = m.group(1).strip() if m else ""
    # The DOE engine passes the response's unit in the same mapping.
    if response in units:
        response_unit = str(units.pop(response) or response_unit)
    unknown = [k for k in units if k not in factors]
    if unknown:
        raise SurrogateError(f"units given for unknown factor {unknown[0]!r}; factors are {factors}")

    table = data[factors + [response]].apply(pd.to_numeric, errors="coerce")
    for col in factors + [response]:
        # NaN marks a failed run; text in a numeric column is a mistake, not a failure
        bad = table[col].isna() & data[col].notna()
        if bad.any():
            raise SurrogateError(
                f"column {col!r} must be numeric, got {data[col][bad].iloc[0]!r} "
                f"(row {data.index[bad][0]!r})"
            )
    keep = table.notna().all(axis=1)
    if block is not None:
        if not isinstance(block, str) or block not in data.columns:
            raise SurrogateError(f"block column {block!r} not in the data; columns are {list(data.columns)}")
        if block in factors or block == response:
            raise SurrogateError(f"the block column {block!r} is also a factor or the response")
        keep &= data[block].notna()
    table = table[keep].astype(float)
    for col in factors + [response]:
        # sums of squares of the fit must stay finite: no inf, nothing near sqrt(float max)
        bad = ~(table[col].abs() <= MAX_MAGNITUDE)
        if bad.any():
            raise SurrogateError(
                f"column {col!r} holds {float(table[col][bad].iloc[0])!r} (row {table.index[bad][0]!r}); values must "
                f"be finite and within ±{MAX_MAGNITUDE:g} (rescale the column's unit)"
            )
    n_dropped = int((~keep).sum())
    Z = table[factors].to_numpy()
    y = table[response].to_numpy()

    if coding is None:
        if not len(Z):
            raise SurrogateError("no complete rows to fit (every response is NaN?)")
        low, high = Z.min(axis=0), Z.max(axis=0)
        coding_source = "data min/max"
        bad = [f for f, lo, hi in zip(factors, low, high) if not hi > lo]
        if bad:
            raise SurrogateError(f"factor {bad[0]!r} takes a single value in the data; it cannot be coded")
        coding = {f: (float(lo), float(hi)) for f, lo, hi in zip(factors, low, high)}
    else:
        coding = check_coding(coding, factors)
        coding_source = "given"
    low = np.array([coding[f][0] for f in factors])
    high = np.array([coding[f][1] for f in factors])
    blocks = None if block is None else data.loc[keep, block].astype(str).to_numpy()
    return TrainingData(tuple(factors), response, response_unit, coding, coding_source, units,
                        Z, to_coded(Z, low, high), y, run_labels(data, keep, factors, response, block),
                        n_dropped, block, blocks)


#: The column of a results table that names its runs (results.csv, validation.csv).
RUN_ID = "run_id"


def run_labels(data: pd.DataFrame, keep, factors, response, block=None) -> pd.Index:
    """Labels of the kept rows: the ``run_id`` column when it names each run once, else the row labels.

    The DOE engine's tables number runs from 1 in ``run_id``; the diagnostics
    (largest leverage, Cook's distance) then name the run a user finds in
    results.csv, not a 0-based row position.
    """
    kept = data.index[np.asarray(keep, dtype=bool)]
    if RUN_ID in data.columns and RUN_ID not in (*factors, response, block):
        ids = data.loc[kept, RUN_ID]
        num = pd.to_numeric(ids, errors="coerce")
        if ids.notna().all() and ids.is_unique:
            if num.notna().all() and (num == np.round(num)).all():
                return pd.Index(num.astype(np.int64).to_numpy())
            return pd.Index(ids.astype(str).to_numpy())
    return kept
