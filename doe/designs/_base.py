"""What every design plug-in shares: the declaration of an option and the design spec.

A design plug-in is a module (or any object) with these attributes:

``TITLE`` : str
    How messages name the design ("a CCD").
``MIN_FACTORS`` : int
    Fewest factors it can be made for.
``OPTIONS`` : tuple of :class:`Option`
    Every key it accepts in ``[design]`` besides ``type``.
``read(table, k) -> dict``
    Validate the ``[design]`` table (a :class:`~doe.toml_table.TomlTable` that
    already refused unknown keys) for ``k`` factors and return a value for every
    declared option; raise ``table.error(key, message)`` on a mistake.
``coded(options, k, seed) -> ndarray of shape (n_runs, k)``
    The design matrix in coded units (-1 = ``low``, +1 = ``high``), rows in
    run order; ``seed`` is the study's seed.

and optionally:

``domain_advice(options) -> str or None``
    Advice appended when design points leave a factor's physical domain.
``runs(options, k) -> int``
    How many runs ``coded`` will make, computed without making them, so that
    a design too large to hold is refused before anything is allocated
    (``[execution] max_runs``); a plug-in without it is checked once made.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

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
