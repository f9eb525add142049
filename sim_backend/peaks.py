"""Peaks of a sampled response that move smoothly with the parameters.

A simulated response is known only at the steps t_k = k dt, while the
trajectory's phase boundaries (the end of the acceleration, the start of the
deceleration, the stop) fall between steps wherever the parameters put them.
Inside a phase the response is smooth, but it jumps at a boundary (the
prescribed acceleration does), and its peak often sits right at one: the arm
lags most at the end of the acceleration and overshoots most just before the
stop. The largest *sample* of a phase then jumps by up to dt |dF/dt| each time
a boundary crosses a step, so a peak read off the samples is a sawtooth in the
parameters.

:func:`phase_peaks` reads each phase's peak from the phase's own smooth piece:

* the values at the phase's two ends are extrapolated from the phase's own
  samples (a quadratic through the nearest three, each vector component
  separately, then the norm), so the jump at a boundary never leaks in;
* a peak between two samples inside the phase is located by the parabola
  through the largest sample and its two neighbours.

Both corrections are of the order dt^3 per phase; they make the peak a smooth
function of where the boundaries fall.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

#: times closer than this to a boundary count as on it [s]
EPS = 1e-12


def _extrapolated_norm(t: np.ndarray, f: np.ndarray, at: float) -> float:
    """|p(at)| for the Lagrange polynomial p through the samples (t, f), component-wise."""
    out = np.zeros(f.shape[1])
    for w, fj in zip(_lagrange_weights(t, at), f):
        out += w * fj
    return float(np.sqrt(out @ out))


def _lagrange_weights(t: np.ndarray, at: float) -> np.ndarray:
    """Weights w with p(at) = w @ f for the Lagrange polynomial p through the samples (t, f)."""
    n = t.size
    w = np.ones(n)
    for j in range(n):
        for i in range(n):
            if i != j:
                w[j] *= (at - t[i]) / (t[j] - t[i])
    return w


def _vertex(t: np.ndarray, y: np.ndarray) -> float:
    """The top of the parabola through three points whose middle one is the largest."""
    h0, h1 = t[1] - t[0], t[2] - t[1]
    d0, d1 = (y[1] - y[0]) / h0, (y[2] - y[1]) / h1
    curv = (d1 - d0) / (h0 + h1)  # half the second derivative
    if not curv < 0.0:
        return float(y[1])
    slope = d0 + curv * h0  # at t[1]
    return float(y[1] - slope * slope / (4.0 * curv))


def _piece_peak(t: np.ndarray, f: np.ndarray, mag: np.ndarray, start: float, end: float | None) -> float:
    """Peak of |f| over one smooth piece [start, end) sampled at ``t`` (ascending, non-empty)."""
    best = float(mag.max())
    i = int(mag.argmax())
    if 0 < i < mag.size - 1:
        best = max(best, _vertex(t[i - 1 : i + 2], mag[i - 1 : i + 2]))
    if t[0] > start + EPS:
        best = max(best, _extrapolated_norm(t[:3], f[:3], start))
    if end is not None:
        best = max(best, _extrapolated_norm(t[-3:], f[-3:], end))
    return best


def phase_peaks(t: np.ndarray, f: np.ndarray, boundaries: Sequence[float],
                phases: Sequence[int], end: float | None = None) -> list[float]:
    """The peak of |f| in each phase, read from the phase's smooth pieces.

    Parameters
    ----------
    t : ndarray of shape (n,)
        Ascending sample times [s], from the start of the cycle.
    f : ndarray of shape (n, d)
        The response's vector (or, with d = 1, scalar) samples.
    boundaries : sequence of float
        Ascending times [s] where the response may jump (the trajectory's
        corners). A sample exactly on a boundary belongs to the piece that
        starts there, as the trajectory's acceleration does.
    phases : sequence of int
        For each of the ``len(boundaries) + 1`` pieces, the phase it belongs to
        (0, 1, ...): pieces of one phase are combined.
    end : float, optional
        The end of the last piece [s] (the cycle's end), which falls between two
        steps as the boundaries do: the last piece is extrapolated to it. None:
        the last sample ends it.

    Returns
    -------
    list of float
        The peak of |f| in each phase (``max(phases) + 1`` values); NaN for a
        phase none of whose pieces holds a sample.
    """
    t = np.asarray(t, dtype=float)
    f = np.asarray(f, dtype=float).reshape(t.size, -1)
    mag = np.sqrt(np.einsum("tk,tk->t", f, f))
    cuts = np.searchsorted(t, np.asarray(boundaries, dtype=float) - EPS, side="left")
    edges = [0, *cuts.tolist(), t.size]
    starts = [float(t[0]) if t.size else 0.0, *map(float, boundaries)]
    ends = [*map(float, boundaries), None if end is None else float(end)]
    peaks = [np.nan] * (max(phases) + 1)
    for piece, phase in enumerate(phases):
        a, b = edges[piece], edges[piece + 1]
        if b <= a:
            continue
        value = _piece_peak(t[a:b], f[a:b], mag[a:b], starts[piece], ends[piece])
        if not value <= peaks[phase]:  # NaN-aware max
            peaks[phase] = value
    return peaks


def column_peaks(t: np.ndarray, f: np.ndarray, boundaries: Sequence[float],
                 phases: Sequence[int], end: float | None = None) -> np.ndarray:
    """:func:`phase_peaks` of each column of ``f`` as a scalar response, all columns at once.

    Returns an array of shape ``(max(phases) + 1, d)``: the peak of ``|f[:, k]|`` in each
    phase, read from the phase's smooth pieces as :func:`phase_peaks` reads it (the
    pieces' ends extrapolated from their own three nearest samples, a peak between
    samples located by the parabola through the largest sample and its neighbours);
    NaN for a phase none of whose pieces holds a sample.
    """
    t = np.asarray(t, dtype=float)
    f = np.asarray(f, dtype=float).reshape(t.size, -1)
    mag = np.abs(f)
    cuts = np.searchsorted(t, np.asarray(boundaries, dtype=float) - EPS, side="left")
    edges = [0, *cuts.tolist(), t.size]
    starts = [float(t[0]) if t.size else 0.0, *map(float, boundaries)]
    ends = [*map(float, boundaries), None if end is None else float(end)]
    out = np.full((max(phases) + 1, f.shape[1]), np.nan)
    cols = np.arange(f.shape[1])
    for piece, phase in enumerate(phases):
        a, b = edges[piece], edges[piece + 1]
        if b <= a:
            continue
        tp, fp, mp = t[a:b], f[a:b], mag[a:b]
        i = mp.argmax(axis=0)
        best = mp[i, cols]
        inner = (i > 0) & (i < mp.shape[0] - 1)
        if inner.any():
            k, c = i[inner], cols[inner]
            h0, h1 = tp[k] - tp[k - 1], tp[k + 1] - tp[k]
            y0, y1, y2 = mp[k - 1, c], mp[k, c], mp[k + 1, c]
            d0, d1 = (y1 - y0) / h0, (y2 - y1) / h1
            curv = (d1 - d0) / (h0 + h1)  # half the second derivative
            slope = d0 + curv * h0  # at the largest sample
            with np.errstate(divide="ignore", invalid="ignore"):
                top = np.where(curv < 0.0, y1 - slope * slope / (4.0 * np.where(curv < 0.0, curv, -1.0)), y1)
            best[inner] = np.maximum(best[inner], top)
        if tp[0] > starts[piece] + EPS:
            best = np.maximum(best, np.abs(_lagrange_weights(tp[:3], starts[piece]) @ fp[:3]))
        if ends[piece] is not None:
            best = np.maximum(best, np.abs(_lagrange_weights(tp[-3:], ends[piece]) @ fp[-3:]))
        out[phase] = np.where(best <= out[phase], out[phase], best)  # NaN-aware max
    return out
