"""How the page writes names, units and numbers: headers with units, names as words, numbers in prose.

Every helper returning HTML escapes what it is given; the plain-text ones are
escaped where they are put.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from doe.report._style import pretty_unit
from doe.report.html import esc
from doe.report.inputs import StudyFolder
from doe.report.labels import display


def _unit(units: dict, name: str) -> str:
    """`` unit`` of ``name`` as plain text (for table headers, captions, titles: escaped where they are put)."""
    u = units.get(name, "")
    return f" {pretty_unit(u)}" if u and u not in ("-", "1") else ""


def _head(text: str, units: dict, name: str) -> str:
    """A table header: ``text`` and the unit of ``name`` in brackets (``mass [kg]``; "predicted N" read as a count)."""
    u = _unit(units, name).strip()
    return f"{text} [{u}]" if u else text


def _unit_headers(df: pd.DataFrame, units: dict) -> pd.DataFrame:
    """``df`` with every factor or response column that has a unit headed ``name [unit]`` (CSV names kept)."""
    return df.rename(columns={c: _head(c, units, c) for c in df.columns if isinstance(c, str) and c in units})


def _u(units: dict, name: str) -> str:
    """`` unit`` of ``name`` as HTML, for prose."""
    return esc(_unit(units, name))


def _words(name: str) -> str:
    """A factor or response name as words, as HTML: the model's declared label, as the figures show it
    (:func:`doe.report.labels.display`), else ``motion_time`` -> ``motion time``."""
    return esc(display(name))


def _q(name: str, value: float, units: dict) -> str:
    """``name = value unit`` for prose, as HTML."""
    return f"{_words(name)} = {prose(value)}{_u(units, name)}"


def prose(v) -> str:
    """A number in the summary's sentences: 3 significant digits (the tables give 6)."""
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
        return str(int(v))
    v = float(v)
    return "–" if math.isnan(v) else f"{v:.3g}"


def _capital(name: str) -> str:
    """``motion_time`` -> ``Motion time``, as plain text."""
    n = display(name)
    return n[:1].upper() + n[1:]


def _cap(name: str) -> str:
    """``motion_time`` -> ``Motion time``, as HTML."""
    return esc(_capital(name))


def _scalar(x):
    a = np.asarray(x)
    return a.item() if a.ndim == 0 else a.ravel()[0]


def response_units(sf: StudyFolder) -> dict[str, str]:
    """Units of factors and responses: from the surrogates, the study, then the model's registry."""
    units = dict(sf.factor_units)
    model = sf.study.get("model")
    if model:
        try:
            from sim_backend import registry

            b = registry.get_backend(model)
            units = {**dict(b.responses), **{k: v.unit for k, v in b.parameters.items()}, **units}
        except Exception:  # noqa: BLE001 - units are a courtesy; the numbers do not depend on them
            pass
    for rs in sf.surrogates.values():
        units.update({k: v for k, v in rs.units.items() if v})
    return units


def _pct(x: float) -> str:
    return "–" if not math.isfinite(x) else f"{100 * x:.2g} %"


def _sig(x: float, digits: int = 3) -> str:
    """``x`` to ``digits`` significant digits, or "none" (no limit)."""
    return "none" if not math.isfinite(x) else f"{x:.{digits}g}"
