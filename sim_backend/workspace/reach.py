"""The LWR's reach, sampled from MuJoCo forward kinematics (:func:`lwr_reach`).

Part of :mod:`sim_backend.workspace` (see its docstring for the task dict and the margins).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from sim_backend.errors import ParameterError
from sim_backend import kinematics
from sim_backend.workspace.lwr_ik import LwrKinematics, _default_lwr


@dataclass(frozen=True, eq=False)
class LwrReach:
    """The LWR's reachable flange positions as a (rho, z) occupancy grid in its base frame.

    Joint 1 turns the arm about the base's z axis, so the reach is a solid of
    revolution: ``rho`` is the horizontal distance from that axis, ``z`` the
    height above the base. Built by :func:`lwr_reach` from sampled forward kinematics.

    Attributes
    ----------
    rho_edges, z_edges : ndarray
        Cell edges [m].
    mask : ndarray of bool, shape (len(z_edges) - 1, len(rho_edges) - 1)
        Reachable cells.
    max_reach : float
        Largest distance of the flange from the shoulder (the origin of DH frame 1,
        on joint 2's axis) found by sampling and refined by a local optimiser [m].
    min_rho : float
        Smallest horizontal distance of the flange from joint 1's axis, same method [m].
    shoulder_z : float
        Height of the shoulder above the base [m].
    """

    rho_edges: np.ndarray
    z_edges: np.ndarray
    mask: np.ndarray
    max_reach: float
    min_rho: float
    shoulder_z: float

    def contains(self, rho, z) -> np.ndarray:
        """Whether base-frame points at horizontal distance ``rho`` and height ``z`` are reachable."""
        rho = np.asarray(rho, dtype=float)
        z = np.asarray(z, dtype=float)
        i = np.searchsorted(self.z_edges, z, side="right") - 1
        k = np.searchsorted(self.rho_edges, rho, side="right") - 1
        ok = (i >= 0) & (i < self.mask.shape[0]) & (k >= 0) & (k < self.mask.shape[1])
        out = np.zeros(np.broadcast(rho, z).shape, dtype=bool)
        out[ok] = self.mask[i[ok], k[ok]]
        return out

    def area_at(self, z: float) -> float:
        """Area of the horizontal slice of the reach at base-frame height ``z`` [m^2]."""
        i = np.searchsorted(self.z_edges, z, side="right") - 1
        if not 0 <= i < self.mask.shape[0]:
            return 0.0
        r = self.rho_edges
        return float(np.sum(np.pi * (r[1:] ** 2 - r[:-1] ** 2)[self.mask[i]]))


@functools.lru_cache(maxsize=4)
def lwr_reach(n_samples: int = 2**16, cell: float = 0.02, seed: int = 0) -> LwrReach:
    """The reach of the default LWR model from sampled MuJoCo forward kinematics.

    Joints 2-5 are drawn from a scrambled Sobol sequence within their limits
    (at most one turn: they are periodic); joints 1 and 6 do not change the
    flange origin's distance from joint 1's axis nor its height. Every cell of a
    ``cell``-sized (rho, z) grid holding a sample is reachable; a morphological
    closing fills cells the samples skipped. The largest distance from the
    shoulder and the smallest distance from joint 1's axis are then refined from
    the best samples with ``scipy.optimize.minimize``.

    Parameters
    ----------
    n_samples : int
        Number of joint samples (a power of 2 keeps the Sobol sequence balanced).
    cell : float
        Grid cell size [m].
    seed : int
        Seed of the Sobol scrambling.

    Raises
    ------
    ParameterError
        If joint 1 cannot turn a full circle (the reach would not be a solid of revolution).
    """
    from scipy import ndimage, optimize
    from scipy.stats import qmc

    kin = _default_lwr()
    if kin.upper[0] - kin.lower[0] < 2 * np.pi - 1e-9:
        raise ParameterError("the LWR reach map needs joint1 to turn a full circle")
    lo = np.maximum(kin.lower[1:5], -np.pi)
    hi = np.minimum(kin.upper[1:5], np.pi)
    u = qmc.Sobol(4, seed=seed).random(n_samples)
    q = np.zeros((n_samples, 6))
    q[:, 1:5] = lo + u * (hi - lo)
    pts = kin.positions(q)  # every sample at once (numpy forward kinematics)
    shoulder_z, _ = _shoulder(kin)
    rho = np.hypot(pts[:, 0], pts[:, 1])
    z = pts[:, 2]

    def dist(qq):  # negative distance of the flange from the shoulder
        p = kin.pose(qq)[0]
        return -math.sqrt(p[0] ** 2 + p[1] ** 2 + (p[2] - shoulder_z) ** 2)

    def horiz(qq):
        p = kin.pose(qq)[0]
        return math.hypot(p[0], p[1])

    bounds = list(zip(kin.lower, kin.upper))
    dsq = rho**2 + (z - shoulder_z) ** 2
    best_far = q[np.argsort(-dsq)[:5]]
    best_near = q[np.argsort(rho)[:5]]
    max_reach = max(-optimize.minimize(dist, x, bounds=bounds, method="L-BFGS-B").fun for x in best_far)
    min_rho = min(optimize.minimize(horiz, x, bounds=bounds, method="L-BFGS-B").fun for x in best_near)
    max_reach = max(max_reach, float(np.sqrt(dsq.max())))
    min_rho = min(min_rho, float(rho.min()))

    top = max_reach + cell
    rho_edges = np.arange(0.0, top + cell, cell)
    z_edges = np.arange(shoulder_z - top, shoulder_z + top + cell, cell)
    hist, _, _ = np.histogram2d(z, rho, bins=(z_edges, rho_edges))
    mask = ndimage.binary_closing(hist > 0, structure=np.ones((3, 3)), iterations=2, border_value=0)
    mask |= hist > 0
    for arr in (rho_edges, z_edges, mask):
        arr.setflags(write=False)
    return LwrReach(rho_edges, z_edges, mask, float(max_reach), float(min_rho), float(shoulder_z))


def _shoulder(kin: LwrKinematics) -> tuple[float, np.ndarray]:
    """Height of the shoulder (origin of DH frame 1, body ``link1``) and that origin in the base frame."""
    kin.pose(np.zeros(6))
    b = kin._mj.mj_name2id(kin.model, kin._mj.mjtObj.mjOBJ_BODY, "link1")
    o = kin.data.xpos[b].copy()
    return float(o[2]), o
