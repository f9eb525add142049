"""The distribution functions the intervals and tables use, without importing ``scipy.stats``.

Each is the :mod:`scipy.special` function that ``scipy.stats`` itself calls for
that distribution, so the numbers are the same bit for bit: ``t.ppf(q, df)`` is
``stdtrit(df, q)``, ``norm.ppf(q)`` is ``ndtri(q)``, ``f.sf(x, d1, d2)`` is
``fdtrc(d1, d2, x)``. Importing ``scipy.stats`` costs about a second (scipy 1.17
builds docstrings at import, scipy#22510); a surrogate answering a limit from
its file, or a report drawn from a folder, needs none of the rest of it.
Levels are in (0, 1) (:func:`surrogate.base.check_level`): at ``q = 0``
``stdtrit`` gives ``+inf`` where ``t.ppf`` gives ``-inf``.
"""

from __future__ import annotations


def t_ppf(q, df):
    """Student's t quantile, ``scipy.stats.t.ppf(q, df)``."""
    from scipy import special

    return special.stdtrit(df, q)


def norm_ppf(q):
    """Standard normal quantile, ``scipy.stats.norm.ppf(q)``."""
    from scipy import special

    return special.ndtri(q)


def f_sf(x, dfn, dfd):
    """Upper tail of the F distribution, ``scipy.stats.f.sf(x, dfn, dfd)``."""
    from scipy import special

    return special.fdtrc(dfn, dfd, x)


__all__ = ["t_ppf", "norm_ppf", "f_sf"]
