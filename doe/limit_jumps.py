"""Where a surrogate's limit jumps, and the points straddling each jump that verification checks.

A first-crossing limit jumps where a local bump of the response, below the limit,
grows to touch the target: at the cable lift's ridge the limit falls from about
1.56 to 1.23 m/s² within a quarter kilogram. Beside such a jump a small error in
the response moves the jump, and every point between the true jump and the
predicted one has the wrong branch's limit: a band that random verification
points rarely hit. So verification also checks the limit on both sides of the
jumps the surrogate predicts:

1. the surrogate's limit on a lattice of the other factors (the check grid's
   levels and the midpoints between them);
2. every lattice edge across which the limit changes by more than the tolerance
   (relative) is bisected on the surrogate :data:`BISECTIONS` times, each time
   keeping the half with the larger change, for as long as the change across the
   interval still exceeds the tolerance; it is a *jump* when it does across the last
   interval (1/64 of the edge): a smooth change shrinks with the interval and drops
   out after a halving or two, a jump keeps its size;
3. up to ``n`` jumps are picked, the largest first and then each farthest (coded)
   from those picked; each gives two points, :data:`OFFSET` (coded) on either
   side of it along its edge.

If the simulator's limits at both points agree with the surrogate's, the true
jump lies within :data:`OFFSET` of the predicted one there, and the limit is
right on both branches beside it. Everything is deterministic: the same
surrogate gives the same points.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from doe.limits import surrogate_limits

#: how far (coded units: a fraction of the factor's half-range) each straddling point lies from the jump
OFFSET = 0.02

#: halvings of a lattice edge that locate a jump (an edge of the 9-level lattice, a quarter of the
#: coded range, to within 1/256 of the range: well inside OFFSET)
BISECTIONS = 6


@dataclass(frozen=True)
class Jump:
    """A jump of the predicted limit: where it is, along which factor, how large."""

    #: the jump's centre (natural units of the other factors)
    point: dict
    #: the factor along whose lattice edge it lies
    factor: str
    #: the change of the limit across it, relative to the smaller side
    size: float
    #: the limit just below and just above the jump along its factor (the bisection's last interval)
    below: float = float("nan")
    above: float = float("nan")


def coded(points: Sequence[dict], factors: Sequence) -> np.ndarray:
    """``points`` (natural units) in the coded units of ``factors``: an array (n points, n factors)."""
    return np.array([[(p[f.name] - f.center) / f.half_range for f in factors] for p in points],
                    dtype=float).reshape(len(points), len(factors))


def _values(rs, an, solve, points) -> np.ndarray:
    """The predicted limit at ``points``, with no limit read as the range's feasible end, the whole range as the other."""
    v, s = surrogate_limits(rs, an, points)
    feasible_end, other_end = (solve.low, solve.high) if an.side == "upper" else (solve.high, solve.low)
    v = np.asarray(v, float).copy()
    status = np.asarray([str(x) for x in s], dtype=object)
    v[status == "all_feasible"] = other_end
    v[~np.isfinite(v)] = feasible_end
    return v


def _change(a, b, solve) -> np.ndarray:
    """|a - b| relative to the smaller of the two (at least a thousandth of the solve range)."""
    floor = 1e-3 * (solve.high - solve.low)
    return np.abs(a - b) / np.maximum(np.minimum(np.abs(a), np.abs(b)), floor)


def find_jumps(rs, an, others: Sequence, solve, levels: Sequence[int] | None, tolerance: float) -> list[Jump]:
    """The jumps of ``rs``'s limit over the other factors (module docstring, steps 1 and 2).

    ``levels``: the check grid's levels per other factor (``[refine] grid_levels``; None for an
    explicit grid: 5 each); the lattice has ``2 l - 1``.
    """
    if not others:
        return []
    levels = levels or (5,) * len(others)
    axes = [np.linspace(f.low, f.high, 2 * max(int(n), 2) - 1) for f, n in zip(others, levels)]
    mesh = np.meshgrid(*axes, indexing="ij")
    shape = mesh[0].shape
    flat = [m.ravel() for m in mesh]
    points = [{f.name: float(c[i]) for f, c in zip(others, flat)} for i in range(flat[0].size)]
    L = _values(rs, an, solve, points).reshape(shape)
    # every edge whose change exceeds the tolerance: (axis, lattice index of its low end)
    edges = []
    for ax in range(len(others)):
        lo = [slice(None)] * len(others)
        hi = [slice(None)] * len(others)
        lo[ax], hi[ax] = slice(0, -1), slice(1, None)
        d = _change(L[tuple(lo)], L[tuple(hi)], solve)
        edges += [(ax, idx) for idx in zip(*np.nonzero(d > tolerance))]
    if not edges:
        return []
    base = np.array([[axes[k][idx[k]] for k in range(len(others))] for _, idx in edges])
    axis = np.array([ax for ax, _ in edges])
    rows = np.arange(len(edges))
    a = base[rows, axis].copy()
    b = np.array([axes[ax][idx[ax] + 1] for ax, idx in edges])
    la = np.array([L[idx] for _, idx in edges])
    lb = np.array([L[tuple(i + (k == ax) for k, i in enumerate(idx))] for ax, idx in edges])

    def at(x, which):
        pts = base[which].copy()
        pts[np.arange(which.size), axis[which]] = x
        return [{f.name: float(p[k]) for k, f in enumerate(others)} for p in pts]

    # an edge is followed while the change across its interval exceeds the tolerance: a smooth
    # change halves with each halving and drops out, a jump keeps its size
    live = rows
    for _ in range(BISECTIONS):
        mid = 0.5 * (a[live] + b[live])
        lm = _values(rs, an, solve, at(mid, live))
        left = _change(la[live], lm, solve) >= _change(lm, lb[live], solve)
        b[live], lb[live] = np.where(left, mid, b[live]), np.where(left, lm, lb[live])
        a[live], la[live] = np.where(left, a[live], mid), np.where(left, la[live], lm)
        live = live[_change(la[live], lb[live], solve) > tolerance]
        if not live.size:
            return []
    centre = at(0.5 * (a[live] + b[live]), live)
    size = _change(la[live], lb[live], solve)
    return [Jump(c, others[axis[i]].name, float(z), float(x), float(y))
            for c, i, z, x, y in zip(centre, live, size, la[live], lb[live])]


def straddling_points(jumps: Sequence[Jump], others: Sequence, n: int, offset: float = OFFSET
                      ) -> list[tuple[dict, int, int]]:
    """Up to ``n`` jumps' straddling points (module docstring, step 3): ``(point, jump number, side)``.

    ``side`` is -1 below the jump along its factor and +1 above it; a jump
    whose points would leave the range is passed over.
    """
    by_name = {f.name: f for f in others}

    usable = [j for j in jumps
              if by_name[j.factor].low <= j.point[j.factor] - offset * by_name[j.factor].half_range
              and j.point[j.factor] + offset * by_name[j.factor].half_range <= by_name[j.factor].high]
    order = sorted(range(len(usable)), key=lambda i: -usable[i].size)  # stable: the lattice's order breaks ties
    if not order or n <= 0:
        return []
    X = coded([j.point for j in usable], others)
    picked = [order[0]]
    while len(picked) < min(n, len(usable)):
        dist = np.min(np.linalg.norm(X[:, None, :] - X[None, picked, :], axis=2), axis=1)
        dist[picked] = -1.0
        best = max(order, key=lambda i: dist[i])  # the first of the largest jumps at the largest distance
        picked.append(best)
    out = []
    for number, i in enumerate(picked):
        j = usable[i]
        f = by_name[j.factor]
        for side in (-1, 1):
            p = dict(j.point)
            p[j.factor] = float(j.point[j.factor] + side * offset * f.half_range)
            out.append((p, number, side))
    return out
