"""The cooperative task: the HOBM, the LWR's placement and the payload path, parsed and checked.

Part of :mod:`sim_backend.workspace` (see its docstring for the task dict and the margins).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from sim_backend.errors import ParameterError
from sim_backend import kinematics


#: default smallest allowed HOBM margin |sin(phi2)| [-]
HOBM_MIN_MARGIN = 0.1
#: default smallest allowed LWR inverse condition number [-]. At the paper's §4
#: pose it is 0.156; 0.02 is about 7 deg from the elbow-stretched or the
#: wrist (theta5 = 0) singularity.
LWR_MIN_MARGIN = 0.02
#: default clearance between the HOBM column and the LWR base axis [m]: a UR10
#: base (0.19 m diameter) beside a 0.2 m column with a few cm to spare.
MIN_CLEARANCE = 0.3




@dataclass(frozen=True)
class HobmSpec:
    """The HOBM of a task.

    Attributes
    ----------
    base : tuple of 2 float
        Column axis position (x, y) [m].
    l1, l2 : float
        Link lengths [m].
    elbow : {"left", "right"}
        Elbow side (sign of ``phi2``).
    z_range : tuple of 2 float
        Lowest and highest payload height the lift or telescope allows [m].
    """

    base: tuple[float, float]
    l1: float
    l2: float
    elbow: kinematics.Elbow
    z_range: tuple[float, float]

    @property
    def r_min(self) -> float:
        """Inner radius of the annulus ``|l1 - l2|`` [m]."""
        return abs(self.l1 - self.l2)

    @property
    def r_max(self) -> float:
        """Outer radius of the annulus ``l1 + l2`` [m]."""
        return self.l1 + self.l2

    def with_base(self, base) -> "HobmSpec":
        """The same HOBM with its column at ``base`` (x, y) [m]."""
        return HobmSpec((float(base[0]), float(base[1])), self.l1, self.l2, self.elbow, self.z_range)


@dataclass(frozen=True)
class LwrSpec:
    """The LWR of a task: base origin (x, y, z) [m], yaw about +z [rad], optional start joints."""

    base: tuple[float, float, float]
    yaw: float = 0.0
    q0: tuple[float, ...] | None = None

    def to_base(self, xyz) -> np.ndarray:
        """World points (..., 3) [m] expressed in the LWR base frame."""
        p = np.asarray(xyz, dtype=float) - np.asarray(self.base)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        x = c * p[..., 0] + s * p[..., 1]
        y = -s * p[..., 0] + c * p[..., 1]
        return np.stack([x, y, p[..., 2]], axis=-1)


@dataclass(frozen=True, eq=False)
class CooperativeTask:
    """A parsed cooperative task: the HOBM, the LWR (or None) and the payload path.

    Build it with :meth:`from_dict` from the dict a backend's ``task(prepared)`` returns.
    """

    hobm: HobmSpec
    lwr: LwrSpec | None
    t: np.ndarray
    xyz: np.ndarray

    @classmethod
    def from_dict(cls, task: Mapping[str, Any] | "CooperativeTask") -> "CooperativeTask":
        """Validate a task dict (see the module docstring) and return it parsed.

        Raises
        ------
        ParameterError
            Naming the first key that is missing or has a wrong value.
        """
        if isinstance(task, CooperativeTask):
            return task
        if not isinstance(task, Mapping):
            raise ParameterError(f"a cooperative task must be a dict, got {type(task).__name__}")
        h = _get(task, "hobm", "task")
        if not isinstance(h, Mapping):
            raise ParameterError("task['hobm'] must be a dict")
        l1 = _positive(_get(h, "l1", "task['hobm']"), "task['hobm']['l1']")
        l2 = _positive(_get(h, "l2", "task['hobm']"), "task['hobm']['l2']")
        base = _vector(_get(h, "base", "task['hobm']"), 2, "task['hobm']['base']")
        elbow = h.get("elbow", "left")
        if elbow not in kinematics.ELBOW_SIGN:
            raise ParameterError(f"task['hobm']['elbow'] must be 'left' or 'right', got {elbow!r}")
        zr = _vector(h.get("z_range", (-math.inf, math.inf)), 2, "task['hobm']['z_range']", finite=False)
        if not zr[0] <= zr[1]:
            raise ParameterError(f"task['hobm']['z_range'] must be (zmin, zmax) with zmin <= zmax, got {zr}")
        hobm = HobmSpec(base, l1, l2, elbow, zr)
        lw = task.get("lwr")
        lwr = None
        if lw is not None:
            if not isinstance(lw, Mapping):
                raise ParameterError("task['lwr'] must be a dict or None")
            lbase = _vector(_get(lw, "base", "task['lwr']"), 3, "task['lwr']['base']")
            yaw = float(lw.get("yaw", 0.0))
            q0 = lw.get("q0")
            if q0 is not None:
                q0 = _vector(q0, 6, "task['lwr']['q0']")
            lwr = LwrSpec(lbase, yaw, q0)
        p = _get(task, "path", "task")
        t = np.array(_get(p, "t", "task['path']"), dtype=float).reshape(-1)  # a copy: frozen below
        xyz = np.asarray(_get(p, "xyz", "task['path']"), dtype=float)
        if xyz.ndim != 2 or xyz.shape[1] != 3 or xyz.shape[0] != t.size or t.size == 0:
            raise ParameterError(
                f"task['path'] must hold t of shape (n,) and xyz of shape (n, 3), n >= 1; "
                f"got t {t.shape} and xyz {xyz.shape}"
            )
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(xyz))):
            raise ParameterError("task['path'] holds non-finite times or positions")
        if np.any(np.diff(t) < 0):
            raise ParameterError("task['path']['t'] must not decrease")
        t.setflags(write=False)
        xyz = xyz.copy()
        xyz.setflags(write=False)
        return cls(hobm, lwr, t, xyz)

    @property
    def height(self) -> float:
        """Task height for the top map: the mean payload height along the path [m]."""
        return float(np.mean(self.xyz[:, 2]))

    def with_column(self, base) -> "CooperativeTask":
        """The same task with the HOBM column at ``base`` (x, y) [m]."""
        return CooperativeTask(self.hobm.with_base(base), self.lwr, self.t, self.xyz)


def _get(m: Mapping, key: str, where: str):
    try:
        return m[key]
    except (KeyError, TypeError):
        raise ParameterError(f"{where} has no key {key!r}") from None


def _positive(v, where: str) -> float:
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise ParameterError(f"{where} must be a number > 0 [m], got {v!r}") from None
    if not (v > 0 and math.isfinite(v)):
        raise ParameterError(f"{where} must be a number > 0 [m], got {v!r}")
    return v


def _vector(v, n: int, where: str, finite: bool = True) -> tuple[float, ...]:
    try:
        a = np.asarray(v, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        a = np.array([])
    if a.size != n or (finite and not np.all(np.isfinite(a))) or np.any(np.isnan(a)):
        raise ParameterError(f"{where} must be a list of {n} finite numbers, got {v!r}")
    return tuple(float(x) for x in a)
