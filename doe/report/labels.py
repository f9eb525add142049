"""Display names of factors and responses in figures: what a reader sees instead of a column name.

A model declares the display names of its responses and parameters
(:attr:`sim_backend.model.Model.labels`, e.g. ``peak_tau_max_hobm`` ->
"peak LWR joint torque with the HOBM"); any other name is shown with its
underscores as spaces and the machines' abbreviations in capitals
(``base_offset`` -> "base offset", ``lwr_reach`` -> "LWR reach").
"""

from __future__ import annotations

import functools
import importlib
import re
import textwrap

#: abbreviations shown in capitals when a name is not declared by a model
ABBREVIATIONS = {"hobm": "HOBM", "lwr": "LWR", "tcp": "TCP", "dof": "DOF"}


@functools.lru_cache(maxsize=1)
def _model_labels() -> dict[str, str]:
    """Every registered model's declared display names (class attributes: no model is built)."""
    from sim_backend import registry

    out: dict[str, str] = {}
    for target in registry.BACKENDS.values():
        module, cls = target.split(":")
        try:
            out.update(dict(getattr(getattr(importlib.import_module(module), cls), "labels", {}) or {}))
        except ImportError:  # a model whose engine is missing cannot name anything either
            continue
    return out


def display(name: str) -> str:
    """The display name of a factor, response or parameter ``name`` (see the module docstring)."""
    name = str(name)
    declared = _model_labels().get(name)
    if declared:
        return declared
    words = re.split(r"[_\s]+", name.strip())
    return " ".join(ABBREVIATIONS.get(w.lower(), w) for w in words if w)


def wrap(text: str, length_in: float, fontsize: float) -> str:
    """``text`` broken into lines no longer than ``length_in`` inches at ``fontsize`` points.

    The width of a character is taken as 0.6 em (DejaVu Sans averages 0.55),
    so a wrapped line fits with a little to spare. A quantity ``name = value
    unit`` is kept on one line.
    """
    chars = max(int(length_in * 72.0 / (0.6 * fontsize)), 12)
    # "mass = 25 kg" stays on one line: no-break spaces (textwrap breaks at ASCII spaces only)
    text = re.sub(r"(\S+) = (\S+)( [^\s,;()]+)?", lambda m: m.group(0).replace(" ", "\u00a0"), text)
    return textwrap.fill(text, chars, break_long_words=False)


#: colour and size of the warning a figure of an inadequate surrogate carries
WARNING_COLOR = "#a33"
WARNING_FONTSIZE = 9.0


def warning_title(fig, text: str) -> None:
    """``text`` as the figure's red, bold super-title, wrapped to the figure's width.

    Bold glyphs are about a tenth wider than regular ones, so the line length
    :func:`wrap` is given is the width at 1.1 times the font size.
    """
    fig.suptitle(wrap(text, 0.95 * fig.get_figwidth(), 1.1 * WARNING_FONTSIZE), color=WARNING_COLOR,
                 fontsize=WARNING_FONTSIZE, fontweight="bold")
