"""The registry of surrogate kinds and :func:`fit`, which dispatches to them.

Adding a kind is one module (a :class:`~surrogate.base.Surrogate` subclass, its
fit function and its options, exported as ``KIND``) plus a line in :data:`KINDS`.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence

import pandas as pd

from surrogate import _fit, gp, maximum
from surrogate._data import check_names, training_data
from surrogate.base import KindSpec, Question, Surrogate, make_question
from surrogate.errors import SurrogateError

#: Kind name -> registry entry (``.cls`` the class, ``.options`` its fit options).
KINDS: dict[str, KindSpec] = {
    "quadratic": _fit.KIND,  # the paper's second-order response surface (closed-form inversion)
    "gp": gp.KIND,  # Gaussian-process (kriging) interpolator, Matérn 5/2 with ARD (scikit-learn)
    "maximum": maximum.KIND,  # the largest of surrogates of component responses (a declared maximum)
}


def kind_of(name: str) -> KindSpec:
    """The registry entry of kind ``name``; a one-line error naming the allowed kinds."""
    try:
        return KINDS[name]
    except (KeyError, TypeError):
        close = difflib.get_close_matches(str(name), list(KINDS), n=3, cutoff=0.6)
        hint = f"did you mean {' or '.join(repr(c) for c in close)}? " if close else ""
        raise SurrogateError(f"surrogate kind {name!r} is unknown; {hint}allowed: {', '.join(KINDS)}") from None


def fit(
    data: pd.DataFrame,
    factors: Sequence[str],
    response: str,
    *,
    kind: str = "quadratic",
    coding: Mapping[str, tuple[float, float]] | str | None = None,
    units: Mapping[str, str] | None = None,
    response_unit: str | None = None,
    study_hash: str | None = None,
    question: Question | Mapping | None = None,
    target: float | None = None,
    side: str | None = None,
    solve: str | None = None,
    **options,
) -> Surrogate:
    """Fit a surrogate of ``response`` over ``factors``.

    Parameters
    ----------
    data : DataFrame, shape (n_runs, ...)
        One row per run; rows whose factors or response are NaN (failed runs)
        are dropped and counted in ``stats["n_dropped"]``.
    factors : list of str
        Column names of the factors; any strings, including Python keywords.
    response : str
        Column name of the response.
    kind : str
        A key of :data:`KINDS`: ``"quadratic"`` (default, the paper's), ``"gp"``, or
        ``"maximum"`` (the largest of surrogates of component responses).
    coding : mapping of str to (float, float), or str, optional
        Factor -> (low, high) natural values mapped to coded -1 / +1 (the study's
        factor ranges, and the design range the inversions search), or the same
        as the CLI's ``--coding`` text, ``"friction=15:45,mass=20:40"``. Default:
        each factor's min and max in ``data`` (stated in the summary).
    units : mapping of str to str, optional
        Factor -> unit, e.g. ``{"friction": "N*m"}``; an entry for the
        response sets ``response_unit``.
    response_unit : str
        Unit of the response; default: a unit in brackets at the end of the
        response's column name (``"peak_force [N]"``), else none (never a guess).
    study_hash : str, optional
        Hash of the study the data came from; written to the JSON file.
    question : Question or mapping, optional
        The study's question (``target``, ``side``, ``solve``; ``response`` and
        ``unit`` default to the fitted ones), stored in the file and used as the
        default of ``limit``/``window``/``optimum``. ``target=``, ``side=`` and
        ``solve=`` set (or override) its fields.
    **options
        Options of the kind (``KINDS[kind].options``). Quadratic: ``transform``
        (None, "log", "boxcox"; for "boxcox" lambda maximises the profile
        likelihood of this regression, predictions are back-transformed),
        ``reduce`` (hierarchical backward elimination at ``alpha``: a main effect
        stays while its square or an interaction with it stays), ``alpha``
        (0.05: significance of ``reduce`` and of the coefficients' intervals).
        ``model`` ("quadratic", "first-order" or "interaction": rsm's SO, FO,
        FO + TWI), ``block`` (a column of block labels: a categorical fixed
        effect, no squares or interactions of its own; see
        :meth:`~surrogate.surface.ResponseSurface.at_block`).
        GP: see :mod:`surrogate.gp`. Maximum: ``components`` (the columns whose
        maximum the response is), ``component_kind`` ("gp"), ``component_options``;
        see :mod:`surrogate.maximum`.

    Returns
    -------
    Surrogate
        A :class:`~surrogate.surface.ResponseSurface` for ``"quadratic"``.
    """
    spec = kind_of(kind)
    factors, response = check_names(data, factors, response)
    unknown = [k for k in options if k not in spec.options]
    if unknown:
        allowed = ", ".join(spec.options) or "none"
        raise SurrogateError(f"option {unknown[0]!r} is not known to the {kind} kind; allowed: {allowed}")
    if spec.check is not None:
        spec.check(**options)
    # a block column is an option of the kinds that declare it (the quadratic's fixed effect)
    block = options.pop("block", None)
    td = training_data(data, factors, response, coding=coding, units=units, response_unit=response_unit,
                       block=block)
    q = make_question(td.factors, td.response, td.response_unit, question,
                      target=target, side=side, solve=solve)
    if spec.needs_table:
        options["data"] = data
    return spec.fit(td, study_hash=study_hash, question=q, **options)


maximum.bind(KINDS, fit)  # the maximum kind fits its components with the other kinds

__all__ = ["KINDS", "fit", "kind_of"]
