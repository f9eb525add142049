"""Polynomial terms in coded units: exponents, readable names, design matrices.

A term is a row of non-negative integer exponents, one per factor: the intercept
is all zeros, ``friction`` is ``[1, 0, 0]``, ``friction^2`` is ``[2, 0, 0]`` and
``friction*mass`` is ``[1, 1, 0]``. Keeping exponents (rather than parsing names)
makes every factor name legal, including Python keywords and names with spaces,
and lets the JSON file describe the model without a formula language.

Coding is done in exactly one place, :func:`to_coded`: ``x = (z - centre) / half``
with ``centre = (low + high) / 2`` and ``half = (high - low) / 2``, so that the
factor range ``[low, high]`` maps to ``[-1, +1]``.
"""

from __future__ import annotations

from itertools import combinations
from math import comb

import numpy as np

INTERCEPT = "Intercept"


def quadratic_exponents(n_factors: int) -> np.ndarray:
    """Exponents of the full quadratic model, in Design-Expert's order.

    Intercept, main effects, two-factor interactions, pure quadratics.

    Returns
    -------
    ndarray of int, shape (n_terms, n_factors)
        ``n_terms = 1 + 2 k + k (k - 1) / 2`` for ``k = n_factors``.
    """
    rows = [np.zeros(n_factors, dtype=int)]
    eye = np.eye(n_factors, dtype=int)
    rows.extend(eye)
    rows.extend(eye[i] + eye[j] for i, j in combinations(range(n_factors), 2))
    rows.extend(2 * eye)
    return np.array(rows, dtype=int).reshape(-1, n_factors)


#: Model orders of :func:`model_exponents` (``[analysis] model``, ``fit(..., model=)``).
MODEL_ORDERS = ("quadratic", "first-order", "interaction")


def model_exponents(n_factors: int, model: str = "quadratic") -> np.ndarray:
    """Exponents of a model order, in the order of :func:`quadratic_exponents`.

    ``"first-order"``: intercept and main effects (rsm's ``FO``); ``"interaction"``:
    also the two-factor interactions (``FO + TWI``); ``"quadratic"``: also the pure
    quadratics (``SO``), exactly :func:`quadratic_exponents`.
    """
    exps = quadratic_exponents(n_factors)
    if model == "quadratic":
        return exps
    degree = exps.sum(axis=1)
    if model == "first-order":
        return exps[degree <= 1]
    if model == "interaction":
        return exps[(degree <= 1) | (exps.max(axis=1) == 1)]
    raise ValueError(f"unknown model order {model!r}")


def model_order(exponents: np.ndarray) -> str:
    """The smallest order of :data:`MODEL_ORDERS` whose terms include every row of ``exponents``."""
    exponents = np.asarray(exponents)
    if np.any(exponents >= 2):
        return "quadratic"
    if np.any(exponents.sum(axis=1) >= 2):
        return "interaction"
    return "first-order"


def term_name(exponents: np.ndarray, factors: list[str]) -> str:
    """Readable name of one term: ``"Intercept"``, ``"a"``, ``"a^2"``, ``"a*b"``."""
    parts = []
    for name, e in zip(factors, exponents):
        if e == 1:
            parts.append(name)
        elif e > 1:
            parts.append(f"{name}^{int(e)}")
    return "*".join(parts) if parts else INTERCEPT


def term_names(exponents: np.ndarray, factors: list[str]) -> list[str]:
    """Readable names of all terms, in row order of ``exponents``."""
    return [term_name(row, factors) for row in exponents]


def contains(big: np.ndarray, small: np.ndarray) -> bool:
    """True when term ``big`` contains term ``small`` (hierarchy: ``a^2`` and ``a*b`` contain ``a``)."""
    return bool(np.all(big >= small) and np.any(big > small) and np.any(small > 0))


def to_coded(z, low, high):
    """Map natural values to coded units: ``low -> -1``, ``high -> +1``.

    Parameters
    ----------
    z : array_like
        Natural values, any shape broadcastable with ``low`` and ``high``.
    low, high : array_like
        Ends of the factor range, in the same natural units as ``z``.
    """
    low = np.asarray(low, dtype=float)
    high = np.asarray(high, dtype=float)
    return (np.asarray(z, dtype=float) - 0.5 * (low + high)) / (0.5 * (high - low))


def to_natural(x, low, high):
    """Inverse of :func:`to_coded`."""
    low = np.asarray(low, dtype=float)
    high = np.asarray(high, dtype=float)
    return 0.5 * (low + high) + 0.5 * (high - low) * np.asarray(x, dtype=float)


def design_matrix(coded: np.ndarray, exponents: np.ndarray) -> np.ndarray:
    """Model matrix of the polynomial.

    Parameters
    ----------
    coded : ndarray, shape (n, n_factors)
        Points in coded units.
    exponents : ndarray of int, shape (n_terms, n_factors)

    Returns
    -------
    ndarray, shape (n, n_terms)
    """
    coded = np.asarray(coded, dtype=float)
    out = np.ones((coded.shape[0], exponents.shape[0]))
    for j, row in enumerate(exponents):
        for i, e in enumerate(row):
            if e:
                out[:, j] *= coded[:, i] ** e
    return out


def natural_transform(exponents: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Linear map from coded to natural-unit coefficients of the same polynomial.

    Substituting ``x_i = (z_i - c_i) / h_i`` into ``prod_i x_i^e_i`` and expanding
    with the binomial theorem gives a polynomial in ``z`` whose monomials all have
    exponents ``<= e`` componentwise; for the hierarchical models fitted here they
    are among the model's own terms. The map is linear, so the covariance of the
    natural coefficients is ``T @ cov @ T.T``.

    Returns
    -------
    ndarray, shape (n_terms, n_terms)
        ``beta_natural = T @ beta_coded``.

    Raises
    ------
    ValueError
        If the expansion produces a monomial that is not a model term (a
        non-hierarchical model); the caller turns it into a SurrogateError.
    """
    c = 0.5 * (np.asarray(low, float) + np.asarray(high, float))
    h = 0.5 * (np.asarray(high, float) - np.asarray(low, float))
    index = {tuple(row): j for j, row in enumerate(exponents)}
    T = np.zeros((len(exponents), len(exponents)))
    for j, row in enumerate(exponents):
        # expansion of prod_i ((z_i - c_i)/h_i)^e_i: a dict monomial -> factor
        terms: dict[tuple, float] = {tuple(np.zeros(len(row), dtype=int)): 1.0}
        for i, e in enumerate(row):
            if e == 0:
                continue
            new: dict[tuple, float] = {}
            for mono, coef in terms.items():
                for m in range(e + 1):
                    k = list(mono)
                    k[i] += m
                    val = coef * comb(e, m) * (-c[i]) ** (e - m) / h[i] ** e
                    new[tuple(k)] = new.get(tuple(k), 0.0) + val
            terms = new
        for mono, coef in terms.items():
            if mono not in index:
                raise ValueError(f"monomial {mono} is not a model term")
            T[index[mono], j] += coef
    return T
