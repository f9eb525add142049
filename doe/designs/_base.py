"""What every design plug-in shares: the contract :class:`DesignType`, an option, the design spec.

A design type is one module that ends with ``DESIGN = DesignType(...)``,
registered in :data:`doe.designs.DESIGNS` by one line
(``"name": "package.module:DESIGN"``). What it can do beyond reading its
options and making its matrix it declares by giving the optional hooks
(``runs``, ``blocks_of``, ``domain_advice``); a hook left out is None, and the
engine asks for it, never probes the plug-in.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Mapping

if TYPE_CHECKING:  # the study loader reads design specs without numpy (a rerun of a finished folder)
    import numpy as np

@dataclass(frozen=True)
class Option:
    """One option a design type accepts in ``[design]``.

    Attributes
    ----------
    name : str
        The key.
    type : str
        What it takes, in words (``"integer >= 0, or [factorial, axial]"``).
    default : object
        Value when the key is left out (None: see ``doc``, or required).
    choices : tuple of str
        The allowed strings, when the option is a choice among words.
    doc : str
        One line on what it does.
    required : bool
        The key must be given.
    """

    name: str
    type: str
    default: Any
    choices: tuple[str, ...] = ()
    doc: str = ""
    required: bool = False


@dataclass(frozen=True)
class DesignSpec:
    """A validated ``[design]`` table: its type and a value for every declared option.

    Make it with :func:`doe.designs.read_design` (from a study file) or
    :func:`doe.designs.design_spec` (from Python).

    Attributes
    ----------
    type : str
        A key of :data:`doe.designs.DESIGNS`.
    options : dict of str to object
        Option name -> value; treat it as read-only.
    """

    type: str
    options: dict[str, Any] = field(default_factory=dict)

    def record(self) -> dict[str, Any]:
        """The JSON-ready description written to ``study.json`` and hashed: the type and every option."""
        return {"type": self.type, **self.options}


@dataclass(frozen=True)
class DesignType:
    """A design type (see the module docstring).

    Attributes
    ----------
    title : str
        How messages name the design ("a CCD").
    min_factors : int
        Fewest factors it can be made for.
    options : tuple of Option
        Every key it accepts in ``[design]`` besides ``type``.
    read : callable
        ``read(table, k) -> dict``: validate the ``[design]`` table (a
        :class:`~doe.toml_table.TomlTable` that already refused unknown keys) for
        ``k`` factors and return a value for every declared option; raise
        ``table.error(key, message)`` on a mistake.
    coded : callable
        ``coded(options, k, seed) -> ndarray of shape (n_runs, k)``: the design
        matrix in coded units (-1 = ``low``, +1 = ``high``), rows in run order;
        ``seed`` is the study's seed.
    runs : callable or None
        ``runs(options, k) -> int``: how many runs ``coded`` will make, computed
        without making them, so that a design too large to hold is refused
        before anything is allocated (``[execution] max_runs``); None: the
        design is checked once made.
    blocks_of : callable or None
        ``blocks_of(options, k) -> ndarray of shape (n_runs,) or None``: the block
        of each run of a blocked design; None: never blocked.
    domain_advice : callable or None
        ``domain_advice(options) -> str or None``: advice appended when design
        points leave a factor's physical domain; None: the generic advice.
    """

    title: str
    min_factors: int
    options: tuple[Option, ...]
    read: Callable[[Any, int], dict]
    coded: Callable[[Mapping[str, Any], int, int], np.ndarray]
    runs: Callable[[Mapping[str, Any], int], int] | None = None
    blocks_of: Callable[[Mapping[str, Any], int], np.ndarray | None] | None = None
    domain_advice: Callable[[Mapping[str, Any]], str | None] | None = None
