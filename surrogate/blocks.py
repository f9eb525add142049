"""Blocks as a categorical fixed effect of the quadratic kind (``fit(..., block=COLUMN)``).

The block labels are coded by treatment contrasts, as R's ``lm`` and rsm do: the
first level (sorted as text) is the reference, and each other level gets an
indicator column and an effect (rsm's ``BlockB2``, here ``Block[B2]``). Blocks
have no squares and no interactions: they shift the intercept only. A surface
with blocks predicts at one block or averaged over the blocks (equal weights);
in both cases the polynomial's intercept is ``b0 + w @ effects`` for a weight
vector ``w``, and its covariance follows by the same linear map, so every
prediction, interval and inversion of the plain surface applies unchanged.
"""

from __future__ import annotations

import numpy as np


def block_term(column: str, level: str) -> str:
    """Readable name of a block effect, e.g. ``"Block[B2]"`` (rsm prints ``BlockB2``)."""
    return f"{column}[{level}]"


def block_map(n_terms: int, n_effects: int, weights) -> np.ndarray:
    """``L`` with ``polynomial params = L @ full params`` (full = terms then block effects).

    The intercept gains ``weights @ effects``; the other terms are unchanged.
    """
    L = np.hstack([np.eye(n_terms), np.zeros((n_terms, n_effects))])
    L[0, n_terms:] = weights
    return L


def block_weights(levels, level=None) -> np.ndarray:
    """Weights of the non-reference effects: one block (``level``) or the average (None)."""
    levels = list(levels)
    if level is None:
        return np.full(len(levels) - 1, 1.0 / len(levels))
    return np.array([1.0 if lv == level else 0.0 for lv in levels[1:]])


__all__ = ["block_term", "block_map", "block_weights"]
