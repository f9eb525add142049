"""Values on the command line and numbers printed by the commands: the one parser, the one formatter.

:func:`parse_sets` reads every command's repeated ``--set NAME=VALUE``;
:func:`parse_number` reads a single numeric option (``--target``);
:func:`fmt` formats every number, vector and point the commands print.
"""

from __future__ import annotations

import json
import math
from typing import Any, Mapping

from doe.errors import HobmError


class ArgumentError(HobmError):
    """A command-line value is malformed (reported as one line, exit code 2)."""


def parse_number(text: str, what: str) -> float:
    """``text`` as a finite float; ``what`` names the option in the message.

    Raises
    ------
    ArgumentError
        Not a number, or not finite.
    """
    try:
        v = float(text)
    except ValueError:
        raise ArgumentError(f"{what} must be a number, got {text!r}") from None
    if not math.isfinite(v):
        raise ArgumentError(f"{what} must be finite, got {text!r}")
    return v


def _value(name: str, text: str) -> Any:
    """A number (negative and exponent forms included), a vector ``[x, y, z]`` or a word."""
    try:
        number = float(text)
    except ValueError:
        number = None
    if number is not None:
        return parse_number(text, f"--set {name}")
    if text.startswith("["):
        try:
            vec = json.loads(text)
        except json.JSONDecodeError:
            vec = None
        if (not isinstance(vec, list) or not vec
                or any(isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x)
                       for x in vec)):
            raise ArgumentError(f"--set {name} must be a vector of finite numbers like "
                                f"[1.3, 1.2, 1.0], got {text!r}")
        return vec
    return text  # a word, e.g. elbow=left


def parse_sets(items: list[str], numbers_only: bool = False) -> dict[str, Any]:
    """``--set`` items as a dict: ``["a=1", "b=-2e-3", "start=[1, 2, 3]", "elbow=left"]``.

    Parameters
    ----------
    items : list of str
        ``NAME=VALUE`` each; a value is a number (made a float), a vector of
        numbers ``[x, y, z]`` (kept as a list), or else a word.
    numbers_only : bool
        Every value must be a number (inverting a surrogate: factor values).

    Returns
    -------
    dict of str to float, list or str
        In the order given.

    Raises
    ------
    ArgumentError
        An item without ``=``, a name or a value; a name given twice; a value
        that is not finite; with ``numbers_only``, a value that is not a number.
    """
    out: dict[str, Any] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name, text = name.strip(), text.strip()
        if not sep or not name or not text:
            raise ArgumentError(f"--set {item!r}: expected NAME=VALUE (a number, a vector "
                                "[x, y, z] or a word)")
        if name in out:
            raise ArgumentError(f"--set gives {name!r} twice")
        out[name] = parse_number(text, f"--set {name}") if numbers_only else _value(name, text)
    return out


def fmt(value: Any, spec: str = ".3f") -> str:
    """A number formatted with ``spec``; a vector as ``[a, b, c]``; a point as ``a = 1, b = 2``.

    Parameters
    ----------
    value : float, sequence of float or mapping of str to float
    spec : str
        A format spec for each number (``".3f"``, ``"g"``, ``".10g"``).
    """
    if isinstance(value, Mapping):
        return ", ".join(f"{k} = {fmt(v, spec)}" for k, v in value.items())
    if isinstance(value, (str, bytes)):
        return str(value)
    try:
        items = list(value)
    except TypeError:
        return format(value, spec)
    return "[" + ", ".join(format(v, spec) for v in items) + "]"
