"""The tables a campaign writes from stored runs: ``results.csv``, ``validation.csv``, ``traces/events.csv``."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from doe.errors import loaded_user_errors
from doe.folder.store import StoredRun


def results_table(natural: pd.DataFrame, factors, responses: Sequence[str], keys: list[str],
                  stored: Mapping[str, StoredRun]) -> pd.DataFrame:
    """One row per run: ``run_id``, the factors (natural units), the responses, ``status``, ``reason``."""
    return results_table_from_store(natural, factors, responses, keys, lambda part: stored,
                                    slice_size=max(len(keys), 1))


#: design runs read back from the store at a time for ``results.csv`` (:func:`results_table_from_store`)
RESULTS_SLICE = 10_000


def results_table_from_store(natural: pd.DataFrame, factors, responses: Sequence[str], keys: list[str],
                             read: Callable[[Sequence[str]], Mapping[str, StoredRun]],
                             slice_size: int = RESULTS_SLICE) -> pd.DataFrame:
    """:func:`results_table` with the runs read ``slice_size`` keys at a time by ``read`` (the store's ``get_many``).

    ``read(part)`` maps each key of ``part`` to its run. Only a slice of the runs
    is held at once, so the memory a campaign needs for its design does not grow
    with a stored run's size times the run count.
    """
    n = len(keys)
    cols = {r: np.empty(n) for r in responses}
    status: list[str] = []
    reason: list[str] = []
    for j in range(0, n, slice_size):
        part = keys[j:j + slice_size]
        runs = read(part)
        for r in responses:
            cols[r][j:j + len(part)] = [float(runs[k].responses.get(r, math.nan)) for k in part]
        status.extend(sys.intern(runs[k].status) for k in part)  # one "done" for every run, not one each
        reason.extend(runs[k].reason for k in part)
    table = pd.DataFrame({"run_id": np.arange(1, n + 1)})
    for f in factors:
        table[f.name] = natural[f.name].to_numpy(dtype=float)
    for r in responses:
        table[r] = cols[r]
    table["status"] = status
    table["reason"] = reason
    return table


def events_table(backend, prepared, points: Sequence[dict], run_ids: Sequence[int]) -> pd.DataFrame:
    """``traces/events.csv``: each design run's instants the model names (e.g. ``stop_time``) [s].

    The model computes them from the point alone (``model.events``), so the
    report can mark them on the traces without knowing how the model moves.
    """
    rows = []
    for rid, point in zip(run_ids, points):
        try:
            ev = backend.events(prepared, point)
        except loaded_user_errors():  # a point the model refuses: its run failed, it has no trace
            ev = {}
        rows.append({"run_id": rid, **ev})
    return pd.DataFrame(rows)


def natural_from_table(path: Path, factors) -> pd.DataFrame | None:
    """The natural factor values read back from a current ``validation.csv`` (floats round-trip)."""
    try:
        table = pd.read_csv(path)
        return pd.DataFrame(table[[f.name for f in factors]].to_numpy(dtype=float),
                            columns=[f.name for f in factors])
    except (OSError, ValueError, KeyError, pd.errors.ParserError):
        return None
