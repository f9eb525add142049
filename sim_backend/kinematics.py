"""Planar kinematics of a HOBM's two links turning about vertical axes.

Both HOBM variants (cable lift and rigid telescopic axis) share this arm: link 1
turns about the column's vertical axis at ``base = (x, y)``, link 2 about a
vertical axis at the tip of link 1. Angles follow the right-hand rule about +z
(counter-clockwise seen from above): ``phi1`` is link 1's angle from the world
x axis, ``phi2`` link 2's angle relative to link 1. The arm is singular when
link 2 is in line with link 1 (``sin(phi2) = 0``): stretched out or folded
back, radial motion of the tip is then impossible (paper §3, Fig. 8).

All functions broadcast over array arguments. Units: m, rad.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from sim_backend.errors import TrajectoryError

Elbow = Literal["left", "right"]
#: sign of phi2 for each elbow side: "left" bends link 2 counter-clockwise.
ELBOW_SIGN = {"left": 1.0, "right": -1.0}


def forward(phi1, phi2, l1: float, l2: float, base=(0.0, 0.0)):
    """Tip of link 2 and of link 1 in the world's horizontal plane.

    Parameters
    ----------
    phi1, phi2 : array_like
        Joint angles [rad]; ``phi2`` relative to link 1.
    l1, l2 : float
        Link lengths [m].
    base : (float, float)
        Column axis position [m].

    Returns
    -------
    tip : ndarray of shape (..., 2)
        Link-2 tip [m].
    elbow : ndarray of shape (..., 2)
        Link-1 tip (the elbow joint) [m].
    """
    phi1 = np.asarray(phi1, dtype=float)
    phi2 = np.asarray(phi2, dtype=float)
    ex = base[0] + l1 * np.cos(phi1)
    ey = base[1] + l1 * np.sin(phi1)
    tx = ex + l2 * np.cos(phi1 + phi2)
    ty = ey + l2 * np.sin(phi1 + phi2)
    return np.stack([tx, ty], axis=-1), np.stack([ex, ey], axis=-1)


def inverse(xy, l1: float, l2: float, base=(0.0, 0.0), elbow: Elbow = "left"):
    """Joint angles that put the link-2 tip at ``xy``.

    Parameters
    ----------
    xy : array_like of shape (..., 2)
        Tip positions in the world's horizontal plane [m].
    l1, l2 : float
        Link lengths [m].
    base : (float, float)
        Column axis position [m].
    elbow : {"left", "right"}
        Elbow side: the sign of ``phi2`` (left: ``phi2 > 0``).

    Returns
    -------
    phi1, phi2 : ndarray
        Joint angles [rad], ``phi2`` in (-pi, pi]. NaN where ``xy`` is out of reach.
    """
    xy = np.asarray(xy, dtype=float)
    dx = xy[..., 0] - base[0]
    dy = xy[..., 1] - base[1]
    r2 = dx * dx + dy * dy
    c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    reach = np.abs(c2) <= 1.0
    c2 = np.clip(c2, -1.0, 1.0)
    s2 = ELBOW_SIGN[elbow] * np.sqrt(1.0 - c2 * c2)
    phi2 = np.arctan2(s2, c2)
    phi1 = np.arctan2(dy, dx) - np.arctan2(l2 * s2, l1 + l2 * c2)
    phi1 = np.where(reach, phi1, np.nan)
    phi2 = np.where(reach, phi2, np.nan)
    return phi1, phi2


def jacobian(phi1, phi2, l1: float, l2: float):
    """Jacobian d(tip)/d(phi) of shape (..., 2, 2) [m/rad]."""
    phi1 = np.asarray(phi1, dtype=float)
    phi2 = np.asarray(phi2, dtype=float)
    s1, c1 = np.sin(phi1), np.cos(phi1)
    s12, c12 = np.sin(phi1 + phi2), np.cos(phi1 + phi2)
    j = np.empty(np.broadcast(phi1, phi2).shape + (2, 2))
    j[..., 0, 0] = -l1 * s1 - l2 * s12
    j[..., 0, 1] = -l2 * s12
    j[..., 1, 0] = l1 * c1 + l2 * c12
    j[..., 1, 1] = l2 * c12
    return j


def singularity_margin(phi2):
    """HOBM singularity margin ``|sin(phi2)|``: 0 in line (singular), 1 at a right angle."""
    return np.abs(np.sin(np.asarray(phi2, dtype=float)))


def check_path(
    points,
    times,
    l1: float,
    l2: float,
    base=(0.0, 0.0),
    elbow: Elbow = "left",
    min_margin: float = 0.1,
    what: str = "trajectory",
):
    """Refuse a path the HOBM cannot follow; return its joint angles otherwise.

    Parameters
    ----------
    points : ndarray of shape (n, 2) or (n, 3)
        Tip (payload) positions along the path [m]; only x, y are used.
    times : ndarray of shape (n,)
        Time of each point [s], for the message.
    min_margin : float
        Smallest allowed ``|sin(phi2)|`` [-].

    Returns
    -------
    phi1, phi2 : ndarray of shape (n,)
        Joint angles along the path [rad], continuous (unwrapped).

    Raises
    ------
    TrajectoryError
        Naming the first time and position where the path leaves the annulus
        ``|l1 - l2| <= r <= l1 + l2`` or the margin drops below ``min_margin``.
    """
    points = np.asarray(points, dtype=float)
    times = np.asarray(times, dtype=float)
    xy = points[:, :2]
    phi1, phi2 = inverse(xy, l1, l2, base, elbow)
    r = np.hypot(xy[:, 0] - base[0], xy[:, 1] - base[1])
    out = np.flatnonzero(np.isnan(phi2))
    if out.size:
        i = out[0]
        raise TrajectoryError(
            f"{what} leaves the HOBM's workspace at t = {times[i]:.3f} s, position "
            f"{fmt_point(points[i])} m: distance from the column {r[i]:.3f} m, reachable "
            f"{abs(l1 - l2):.3f} to {l1 + l2:.3f} m"
        )
    margin = singularity_margin(phi2)
    low = np.flatnonzero(margin < min_margin)
    if low.size:
        i = low[0]
        raise TrajectoryError(
            f"{what} comes near a HOBM singularity (link 2 in line with link 1) at "
            f"t = {times[i]:.3f} s, position {fmt_point(points[i])} m: |sin(phi2)| = "
            f"{margin[i]:.3f} < {min_margin:g}; move the path or the column, or "
            f"change the elbow side"
        )
    return np.unwrap(phi1), np.unwrap(phi2)


def fmt_point(p, spec: str = ".3f") -> str:
    """A point or vector as ``[a, b, c]`` for messages (the one formatter of sim_backend)."""
    return "[" + ", ".join(format(v, spec) for v in p) + "]"
