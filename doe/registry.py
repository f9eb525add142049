"""One shape for every plug-in registry of ``doe``: a name -> a lazily imported ``"module:attr"``.

:class:`Registry` holds the design types (:data:`doe.designs.DESIGNS`) and the
executors (:data:`doe.execution.EXECUTORS`). An entry is a ``"module:attr"``
string, imported the first time it is asked for (naming a plug-in costs
nothing until it is used), or the object itself (a plug-in registered from
Python, e.g. by a test). :meth:`Registry.load` refuses an unknown name in one
line that lists the registered names, the closest first ("did you mean").
Registering a new plug-in is one line: ``REGISTRY["name"] = "package.module:attr"``.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping, MutableMapping
from typing import Any, Callable

from doe.toml_table import nearest_names


class Registry(MutableMapping):
    """Plug-ins by name (see the module docstring).

    Parameters
    ----------
    what : str
        What the plug-ins are, for messages (``"design type"``, ``"executor"``).
    entries : mapping of str to str or object
        Name -> ``"module:attr"`` (imported when first asked for) or the plug-in itself.
    error : callable
        Makes the exception :meth:`load` raises for an unknown name from its message.
    """

    def __init__(self, what: str, entries: Mapping[str, Any], error: Callable[[str], Exception]):
        self.what, self._error = what, error
        self._entries: dict[str, Any] = dict(entries)
        self._loaded: dict[str, Any] = {}

    def __getitem__(self, name: str) -> Any:
        target = self._entries[name]
        if not isinstance(target, str):
            return target
        if name not in self._loaded:
            module, _, attr = target.partition(":")
            self._loaded[name] = getattr(importlib.import_module(module), attr)
        return self._loaded[name]

    def __setitem__(self, name: str, target: Any) -> None:
        self._entries[name] = target
        self._loaded.pop(name, None)

    def __delitem__(self, name: str) -> None:
        del self._entries[name]
        self._loaded.pop(name, None)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"Registry({self.what!r}, {self._entries!r})"

    def unknown(self, name: object) -> Exception:
        """The error for a name not registered: the registered names, the closest first."""
        return self._error(f"unknown {self.what} {name!r}; {nearest_names(str(name), self._entries)}")

    def load(self, name: str) -> Any:
        """The plug-in registered as ``name``, imported if needed; :meth:`unknown`'s error if none is."""
        if not isinstance(name, str) or name not in self._entries:
            raise self.unknown(name)
        return self[name]
