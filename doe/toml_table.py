"""Reading one TOML table of a study file: typed values, unknown keys refused, one-line errors.

:class:`TomlTable` is what :func:`doe.study.load_study` and the design plug-ins
(:mod:`doe.designs`) read their tables with; every mistake is a
:class:`~doe.errors.StudyError` naming the file, the key path, what was found and
what is allowed.
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Any

from doe.errors import StudyError


def nearest_names(name: str, allowed) -> str:
    """Text listing the allowed names, the closest to ``name`` first (for messages)."""
    allowed = sorted(allowed)
    close = difflib.get_close_matches(name, allowed, n=3, cutoff=0.6)
    listing = ", ".join(repr(a) for a in allowed)
    if close:
        return f"did you mean {' or '.join(repr(c) for c in close)}? allowed: {listing}"
    return f"allowed: {listing}"


def kind(v: Any) -> str:
    """The TOML kind of ``v`` for messages ("an integer", "a string", ...)."""
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "an array", dict: "a table"}.get(type(v), type(v).__name__)


class TomlTable:
    """A TOML table being read: hands out typed values, refuses keys not in ``allowed``.

    Parameters
    ----------
    path : Path
        The study file (named in messages).
    key : str
        Key path of the table (``"design"``, ``"factors[0]"``; ``""`` for the top level).
    data : object
        The parsed table; anything but a dict is refused.
    allowed : tuple of str
        The keys the table may hold.
    """

    def __init__(self, path: Path, key: str, data: Any, allowed: tuple[str, ...]):
        self.path, self.key = path, key
        if not isinstance(data, dict):
            raise StudyError(path, key, f"expected a table, found {kind(data)} {data!r}")
        self.data = data
        unknown = [k for k in data if k not in allowed]
        if unknown:
            k = unknown[0]
            raise StudyError(path, self.sub(k), f"unknown key {k!r}; {nearest_names(k, allowed)}")

    def sub(self, k: str) -> str:
        """Key path of ``k`` in this table."""
        return f"{self.key}.{k}" if self.key else k

    def error(self, k: str, message: str) -> StudyError:
        """The error for key ``k`` (raise it)."""
        return StudyError(self.path, self.sub(k), message)

    def has(self, k: str) -> bool:
        return k in self.data

    def required(self, k: str) -> Any:
        if k not in self.data:
            raise StudyError(self.path, self.sub(k), "missing required key")
        return self.data[k]

    def str(self, k: str, default: str | None = None, required: bool = False) -> str | None:
        v = self.required(k) if required else self.data.get(k, default)
        if v is not None and not isinstance(v, str):
            raise self.error(k, f"expected a string, found {kind(v)} {v!r}")
        return v

    def number(self, k: str, default: float | None = None, required: bool = False) -> float | None:
        v = self.required(k) if required else self.data.get(k, default)
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.error(k, f"expected a finite number, found {kind(v)} {v!r}")
        return float(v)

    def int(self, k: str, default: int | None = None, minimum: int | None = None) -> int | None:
        v = self.data.get(k, default)
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.error(k, f"expected an integer, found {kind(v)} {v!r}")
        if minimum is not None and v < minimum:
            raise self.error(k, f"expected an integer >= {minimum}, found {v!r}")
        return v

    def bool(self, k: str, default: bool) -> bool:
        v = self.data.get(k, default)
        if not isinstance(v, bool):
            raise self.error(k, f"expected true or false, found {kind(v)} {v!r}")
        return v

    def choice(self, k: str, choices: tuple[str, ...], default: str | None) -> str | None:
        v = self.str(k, default)
        if v is not None and v not in choices:
            raise self.error(k, f"found {v!r}; allowed: {', '.join(repr(c) for c in choices)}")
        return v
