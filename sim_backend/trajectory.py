"""Point-to-point payload paths with a trapezoidal velocity profile.

The payload moves on the straight segment from ``start`` to ``end``: it
accelerates at ``acceleration`` up to ``cruise_speed``, cruises, decelerates at
the same rate and stops; the profile is triangular when the move is too short
to reach the cruise speed. It then dwells at rest, which is when the HOBM's
links oscillate and pull on the robot (paper §4, Fig. 10).

Position, velocity and acceleration are exact (piecewise polynomials), so the
robot's effort ``m (a - g) - T`` uses the true acceleration rather than a
finite difference of sampled positions.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from sim_backend.errors import ParameterError


@dataclass(frozen=True)
class TrapezoidalMove:
    """A straight rest-to-rest move with a trapezoidal (or triangular) speed profile.

    Parameters
    ----------
    start, end : tuple of 3 float
        End points in the world frame [m].
    acceleration : float
        Acceleration and deceleration magnitude [m/s^2], > 0.
    cruise_speed : float
        Speed cap [m/s], > 0.
    dwell : float
        Time at rest after the stop [s], >= 0.
    """

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    acceleration: float
    cruise_speed: float
    dwell: float

    def __post_init__(self):
        if not (self.acceleration > 0 and np.isfinite(self.acceleration)):
            raise ParameterError(f"acceleration must be a finite number > 0 [m/s^2], got {self.acceleration!r}")
        if not (self.cruise_speed > 0 and np.isfinite(self.cruise_speed)):
            raise ParameterError(f"cruise_speed must be a finite number > 0 [m/s], got {self.cruise_speed!r}")
        if not (self.dwell >= 0 and np.isfinite(self.dwell)):
            raise ParameterError(f"dwell must be a finite number >= 0 [s], got {self.dwell!r}")
        if self.length <= 0:
            raise ParameterError("trajectory start and end are the same point: nothing to move")

    @functools.cached_property
    def length(self) -> float:
        """Path length [m]."""
        return float(np.linalg.norm(np.subtract(self.end, self.start)))

    @functools.cached_property
    def direction(self) -> np.ndarray:
        """Unit vector from start to end, shape (3,)."""
        d = np.subtract(self.end, self.start, dtype=float)
        return d / np.linalg.norm(d)

    @functools.cached_property
    def peak_speed(self) -> float:
        """Highest speed reached [m/s]: the cruise speed, or less on a triangular profile."""
        return float(min(self.cruise_speed, np.sqrt(self.acceleration * self.length)))

    @functools.cached_property
    def accel_time(self) -> float:
        """Duration of the acceleration (and of the deceleration) phase [s]."""
        return self.peak_speed / self.acceleration

    @functools.cached_property
    def motion_time(self) -> float:
        """Time at which the payload stops [s]."""
        v, a = self.peak_speed, self.acceleration
        return self.length / v + v / a

    @property
    def duration(self) -> float:
        """Motion time plus dwell [s]."""
        return self.motion_time + self.dwell

    def profile(self, t):
        """Arc length, speed and signed acceleration along the path.

        Parameters
        ----------
        t : array_like
            Times [s]; before 0 the payload is at the start, after the motion
            time at the end.

        Returns
        -------
        s, v, a : ndarray
            Arc length [m], speed [m/s] and tangential acceleration [m/s^2].
            At the corners of the profile the acceleration of the phase that
            starts there is returned (right-continuous).
        """
        t = np.asarray(t, dtype=float)
        a, v = self.acceleration, self.peak_speed
        ta, tm, L = self.accel_time, self.motion_time, self.length
        tc = tm - ta  # start of deceleration
        s = np.where(
            t < ta,
            0.5 * a * t**2,
            np.where(t < tc, 0.5 * a * ta**2 + v * (t - ta), L - 0.5 * a * (tm - t) ** 2),
        )
        vel = np.where(t < ta, a * t, np.where(t < tc, v, a * (tm - t)))
        acc = np.where(t < ta, a, np.where(t < tc, 0.0, -a))
        before, after = t < 0, t >= tm
        s = np.where(before, 0.0, np.where(after, L, s))
        vel = np.where(before | after, 0.0, vel)
        acc = np.where(before | after, 0.0, acc)
        # a cruise phase of zero length (triangular profile) must not report 0 at ta
        return s, vel, acc

    def sample(self, t):
        """Position, velocity and acceleration vectors at times ``t``.

        Returns
        -------
        pos, vel, acc : ndarray of shape (n, 3)
            [m], [m/s], [m/s^2] in the world frame.
        """
        s, v, a = self.profile(t)
        d = self.direction
        p0 = np.asarray(self.start, dtype=float)
        return p0 + s[:, None] * d, v[:, None] * d, a[:, None] * d

    def sample_into(self, t, pos, acc) -> None:
        """:meth:`sample`'s position and acceleration written into ``pos`` and ``acc``.

        The batched runner's hot path: one pass per phase over ``t`` (sorted,
        ascending) instead of nested ``where``; same numbers as :meth:`sample`.

        Parameters
        ----------
        t : ndarray of shape (n,)
            Ascending times [s].
        pos, acc : ndarray of shape (n, 3)
            Filled with [m] and [m/s^2].
        """
        a, v = self.acceleration, self.peak_speed
        ta, tm, L = self.accel_time, self.motion_time, self.length
        tc = tm - ta
        i0, i1, i2, i3 = np.searchsorted(t, (0.0, ta, tc, tm))
        i2 = max(i2, i1)
        s = np.empty(t.shape)
        sa = np.zeros(t.shape)
        s[:i0] = 0.0
        s[i0:i1] = 0.5 * a * t[i0:i1] ** 2
        sa[i0:i1] = a
        s[i1:i2] = 0.5 * a * ta**2 + v * (t[i1:i2] - ta)
        s[i2:i3] = L - 0.5 * a * (tm - t[i2:i3]) ** 2
        sa[i2:i3] = -a
        s[i3:] = L
        d = self.direction
        np.multiply(s[:, None], d, out=pos)
        pos += np.asarray(self.start, dtype=float)
        np.multiply(sa[:, None], d, out=acc)
