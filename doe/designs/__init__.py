"""Design types as plug-ins: one module per type, and the registry :data:`DESIGNS`.

Each module (:mod:`~doe.designs.ccd`, :mod:`~doe.designs.box_behnken`,
:mod:`~doe.designs.full_factorial`, :mod:`~doe.designs.lhs`) declares its
options and makes its coded design with pyDOE3; the contract is
:class:`doe.designs._base.DesignType`. Adding a design type is one module plus
one line in :data:`DESIGNS` (a :class:`doe.registry.Registry`). The study loader hands the ``[design]`` table to
:func:`read_design`, which picks the plug-in named by ``type``; the plug-in
validates its own options. :func:`doe.design.make_design` turns the spec into
the design matrix.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from doe.designs._base import DesignSpec, DesignType, Option
from doe.errors import DesignError, StudyError
from doe.registry import Registry
from doe.toml_table import TomlTable, kind, nearest_names

#: ``[design] type`` -> its :class:`DesignType`, imported when first used
DESIGNS = Registry("design type", {
    "ccd": "doe.designs.ccd:DESIGN",
    "box-behnken": "doe.designs.box_behnken:DESIGN",
    "full-factorial": "doe.designs.full_factorial:DESIGN",
    "lhs": "doe.designs.lhs:DESIGN",
}, DesignError)


def get_design(name: str) -> DesignType:
    """The design type registered as ``name``.

    Raises
    ------
    DesignError
        ``name`` is not registered; the message lists the registered types.
    """
    return DESIGNS.load(name)


def option_names(name: str) -> tuple[str, ...]:
    """The keys design type ``name`` accepts besides ``type``."""
    return tuple(o.name for o in get_design(name).options)


def read_design(path: Path, raw: Any, k: int) -> DesignSpec:
    """Validate a study's ``[design]`` table for ``k`` factors and return its spec.

    Parameters
    ----------
    path : Path
        The study file (named in messages).
    raw : object
        The parsed ``[design]`` table (None when the study has none).
    k : int
        Number of factors.

    Raises
    ------
    StudyError
        No table, no or an unknown ``type`` (the message lists the registered
        types), a key the type does not accept, too few factors, or a bad value.
    """
    if raw is None:
        raise StudyError(path, "design", "missing required table [design]")
    if not isinstance(raw, dict):
        raise StudyError(path, "design", f"expected a table, found {kind(raw)} {raw!r}")
    typ = raw.get("type")
    if typ is None:
        raise StudyError(path, "design.type", "missing required key; allowed: "
                         + ", ".join(repr(t) for t in DESIGNS))
    if not isinstance(typ, str) or typ not in DESIGNS:
        raise StudyError(path, "design.type", f"unknown design type {typ!r}; "
                         + nearest_names(str(typ), DESIGNS))
    plugin = DESIGNS.load(typ)
    table = TomlTable(path, "design", raw, ("type",) + option_names(typ))
    if k < plugin.min_factors:
        raise StudyError(path, "factors", f"{plugin.title} needs at least {plugin.min_factors} "
                                          f"factors, found {k}")
    return DesignSpec(typ, dict(plugin.read(table, k)))


def design_runs(spec: DesignSpec, k: int) -> int | None:
    """How many runs ``spec`` makes for ``k`` factors, without making it (None: the plug-in cannot tell)."""
    runs = get_design(spec.type).runs
    return None if runs is None else int(runs(spec.options, k))


def design_spec(type: str, **options: Any) -> DesignSpec:
    """A spec from Python: the declared defaults of ``type``, overridden by ``options``.

    The values are taken as given (a study file goes through :func:`read_design`,
    which validates them).

    Raises
    ------
    DesignError
        Unknown type, or an option the type does not declare.
    """
    plugin = get_design(type)
    names = option_names(type)
    for name in options:
        if name not in names:
            raise DesignError(f"design type {type!r} has no option {name!r}; "
                              f"{nearest_names(name, names)}")
    return DesignSpec(type, {o.name: options.get(o.name, o.default) for o in plugin.options})


__all__ = ["DESIGNS", "DesignSpec", "DesignType", "Option", "design_runs", "design_spec", "get_design", "option_names",
           "read_design"]
