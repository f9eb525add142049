"""Values on the command line and numbers printed by the commands: the one parser, the one formatter.

:func:`parse_sets` reads every command's repeated ``--set NAME=VALUE``, and
:func:`parse_grid` the grid form ``--set NAME=v1,v2,...`` / ``--set NAME=lo:hi:n``
(:func:`grid_points` spans it); :func:`parse_number` reads a single numeric option
(``--target``); :func:`negative_values` lets an option take a negative number
(``--target -1e6``); :func:`fmt` formats every number, vector and point the
commands print and :func:`to_json` every ``--json`` document.
"""

from __future__ import annotations

import itertools
import json
import math
import re
import sys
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


#: most points a ``--set`` grid may span (a mistyped ``lo:hi:n`` should not run for hours)
MAX_GRID = 100_000


def _grid_values(name: str, text: str) -> list[float]:
    """``v``, ``v1,v2,...`` or ``lo:hi:n`` (n evenly spaced values, ends included) as floats."""
    what = f"--set {name}"
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ArgumentError(f"{what}={text}: a range is lo:hi:n, e.g. {name}=10:50:5")
        lo, hi = (parse_number(x, what) for x in parts[:2])
        try:
            n = int(parts[2])
        except ValueError:
            raise ArgumentError(f"{what}={text}: n in lo:hi:n must be a whole number, got {parts[2]!r}") from None
        if n < 1 or (n == 1 and lo != hi):
            raise ArgumentError(f"{what}={text}: n in lo:hi:n must be at least 2 (1 when lo == hi)")
        # from n alone, before a value is made: 1e10 points would be 75 GiB
        if n > MAX_GRID:
            raise ArgumentError(f"{what}={text}: n = {n:,} values; a --set grid spans at most {MAX_GRID:,} points")
        if not math.isfinite(hi - lo):
            raise ArgumentError(f"{what}={text}: the range from lo to hi is not a finite number "
                                "(|hi - lo| overflows); give closer ends")
        # 12 digits: 0.6:2:3 gives 1.3, not linspace's 1.2999999999999998
        import numpy as np

        return [float(f"{v:.12g}") for v in np.linspace(lo, hi, n)]
    items = [x.strip() for x in text.split(",")]
    if any(not x for x in items):
        raise ArgumentError(f"{what}={text}: a list is v1,v2,... with a number between every comma")
    return [parse_number(x, what) for x in items]


def is_grid_value(text: str) -> bool:
    """Whether a ``--set`` value is a list ``v1,v2,...`` or a range ``lo:hi:n`` (not a vector ``[...]``)."""
    text = text.strip()
    return not text.startswith("[") and ("," in text or ":" in text)


def parse_grid(items: list[str]) -> tuple[dict[str, list[float]], bool]:
    """``--set`` items of factor values, each one number or a grid of them.

    Parameters
    ----------
    items : list of str
        ``NAME=VALUE`` each, VALUE a number (``-3``, ``1e-2``), a list
        ``v1,v2,...`` or a range ``lo:hi:n`` (``n`` values from ``lo`` to ``hi``).

    Returns
    -------
    values : dict of str to list of float
        In the order given.
    is_grid : bool
        Whether any item gave a list or a range (the command then prints a table).

    Raises
    ------
    ArgumentError
        A malformed item, a name given twice, a value that is not a finite
        number, or a grid of more than :data:`MAX_GRID` points.
    """
    out: dict[str, list[float]] = {}
    is_grid = False
    for item in items:
        name, sep, text = item.partition("=")
        name, text = name.strip(), text.strip()
        if not sep or not name or not text:
            raise ArgumentError(f"--set {item!r}: expected NAME=VALUE, NAME=v1,v2,... or NAME=lo:hi:n")
        if name in out:
            raise ArgumentError(f"--set gives {name!r} twice")
        is_grid |= is_grid_value(text)
        out[name] = _grid_values(name, text)
        n = math.prod(len(v) for v in out.values())
        if n > MAX_GRID:  # before the next name's values are made
            raise ArgumentError(f"--set spans {n:,} points; at most {MAX_GRID:,}")
    return out, is_grid


def grid_points(values: Mapping[str, list[float]]) -> list[dict[str, float]]:
    """Every combination of ``values`` (the last name varies fastest), as points."""
    names = list(values)
    return [dict(zip(names, combo)) for combo in itertools.product(*(values[n] for n in names))]


_NEGATIVE = re.compile(r"^-(\d|\.\d|inf$|nan$)", re.IGNORECASE)


def negative_values(argv: list[str]) -> list[str]:
    """``["--target", "-1e6"]`` -> ``["--target=-1e6"]``, so that argparse reads it as the value.

    argparse takes a token that starts with ``-`` for an option unless it looks
    like a plain negative number (``-3``, ``-0.5``); exponents (``-1e6``) are not
    recognised. A long option followed by a negative number is joined with it.
    """
    out: list[str] = []
    i = 0
    while i < len(argv):
        tok = argv[i]
        if (tok.startswith("--") and "=" not in tok and len(tok) > 2 and i + 1 < len(argv)
                and _NEGATIVE.match(argv[i + 1])):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def plain(obj: Any) -> Any:
    """``obj`` with numpy scalars and arrays made Python numbers and lists, NaN and inf made None."""
    if isinstance(obj, Mapping):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    # no numpy object can exist before numpy is imported: the CLI does not import it for this
    np = sys.modules.get("numpy")
    if np is None:
        if isinstance(obj, bool):
            return bool(obj)
        if isinstance(obj, int):
            return int(obj)
        if isinstance(obj, float):
            v = float(obj)
            return v if math.isfinite(v) else None
        return obj
    if isinstance(obj, np.ndarray):
        return plain(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.str_):
        return str(obj)
    return obj


def to_json(obj: Any) -> str:
    """The ``--json`` output of a command: strict JSON (no NaN), one document, a final newline."""
    return json.dumps(plain(obj), indent=1, allow_nan=False, ensure_ascii=False) + "\n"
