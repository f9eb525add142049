"""How a unit is spelled for people: ``N*m`` -> ``N·m``, ``m/s^2`` -> ``m/s²``.

Study files, CSV headers and JSON keep the ASCII spelling they were given (it is
what scripts match on); every text a person reads (the terminal's answers and
warnings, summaries, notebook views and the report) shows the unit through
:func:`display_unit`, so one quantity reads the same everywhere. It lives here,
below ``doe``, so that the surrogate's own texts and the CLI and report use the
one function.
"""

from __future__ import annotations

import re

_SUPERSCRIPT = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")
_POWER = re.compile(r"\^(-?\d+)")


def display_unit(unit: str | None) -> str:
    """``unit`` as shown to a reader: ``*`` as a middle dot, ``^n`` as a superscript.

    >>> display_unit("N*m*s/rad"), display_unit("m/s^2"), display_unit("s^-1")
    ('N·m·s/rad', 'm/s²', 's⁻¹')
    """
    if not unit:
        return ""
    return _POWER.sub(lambda m: m.group(1).translate(_SUPERSCRIPT), str(unit).replace("*", "·"))
