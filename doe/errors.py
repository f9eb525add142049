"""The errors of the ``doe`` layer, and the set of every user-facing error.

Every mistake a user can make raises one of :data:`USER_ERRORS`: a
:class:`HobmError` of ``doe`` (a bad study file, a design that cannot be made, a
locked store), a :class:`sim_backend.errors.ModelError` (an unknown parameter, a
path the HOBM cannot follow) or a :class:`surrogate.errors.SurrogateError` (a
surrogate asked outside its factors). The lower packages own their errors and
never import ``doe``; the CLI turns any of them into one line on stderr and exit
code 2. Anything else is a bug and keeps its traceback.

``ParameterError``, ``TrajectoryError``, ``CapabilityError`` and
``SurrogateError`` are re-exported here under their old import path.
"""

from __future__ import annotations

from sim_backend.errors import CapabilityError, ModelError, ParameterError, TrajectoryError
from surrogate.errors import SurrogateError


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




#: every exception class that reports a user's mistake (caught by the CLI)
USER_ERRORS: tuple[type[Exception], ...] = (HobmError, ModelError, SurrogateError)

__all__ = ["HobmError", "StudyError", "DesignError", "StoreError", "ResourceError", "ModelError", "ParameterError",
           "TrajectoryError", "CapabilityError", "SurrogateError", "USER_ERRORS"]
