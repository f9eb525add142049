"""The errors of the ``doe`` layer, and the set of every user-facing error.

Every mistake a user can make raises one of :data:`USER_ERRORS`: a
:class:`HobmError` of ``doe`` (a bad study file, a design that cannot be made, a
locked store), a :class:`sim_backend.errors.ModelError` (an unknown parameter, a
path the HOBM cannot follow) or a :class:`surrogate.errors.SurrogateError` (a
surrogate asked outside its factors). The lower packages own their errors and
never import ``doe``; the CLI turns any of them into one line on stderr and exit
code 2. Anything else is a bug and keeps its traceback.

``ParameterError``, ``TrajectoryError``, ``CapabilityError`` and
``SurrogateError`` are importable from here too, so that a caller of ``doe``
finds every error it may catch in one module.
"""

from __future__ import annotations

import sys

from sim_backend.errors import CapabilityError, ModelError, ParameterError, TrajectoryError


class HobmError(Exception):
    """Root of every error that hobm-doe reports to a user."""


class StudyError(HobmError):
    """A study file is missing, unreadable or invalid.

    The message names the file, the key path, what was expected and what was found.
    """

    def __init__(self, path, key: str | None, message: str):
        self.path = str(path) if path is not None else None
        self.key = key
        self.detail = message
        where = self.path or "<study>"
        if key:
            where = f"{where}: [{key}]"
        super().__init__(f"{where}: {message}")


class DesignError(HobmError):
    """A design cannot be made, or its points leave the physical domain."""


class StoreError(HobmError):
    """The result store is locked by another run or cannot be used."""


class ResourceError(HobmError):
    """The machine ran out of something (memory): its state, never a run's result."""


class StudyWarning(UserWarning):
    """A legal study whose design wastes or double-counts runs, or whose choice has a known weakness."""


def __getattr__(name: str):
    # ``SurrogateError`` and ``USER_ERRORS`` import ``surrogate`` only when asked for:
    # importing it costs the CLI's start-up ~1 s (statsmodels), and most commands never fit
    if name == "SurrogateError":
        from surrogate.errors import SurrogateError

        return SurrogateError
    if name == "USER_ERRORS":
        #: every exception class that reports a user's mistake
        from surrogate.errors import SurrogateError

        return (HobmError, ModelError, SurrogateError)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def loaded_user_errors() -> tuple[type[Exception], ...]:
    """:data:`USER_ERRORS` without importing ``surrogate``.

    A :class:`SurrogateError` can only have been raised once ``surrogate`` is
    imported, so a ``surrogate`` not yet imported has nothing to add. The CLI
    evaluates this in its ``except`` clause, i.e. only when something was raised.
    """
    mod = sys.modules.get("surrogate.errors")
    return (HobmError, ModelError) + ((mod.SurrogateError,) if mod is not None else ())

__all__ = ["HobmError", "StudyError", "StudyWarning", "DesignError", "StoreError", "ResourceError", "ModelError",
           "ParameterError",
           "TrajectoryError", "CapabilityError", "SurrogateError", "USER_ERRORS"]
