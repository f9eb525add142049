"""How smooth the peak responses are in the parameters, against the plain largest sample.

A peak read off the time steps jumps whenever a phase boundary (the end of the
acceleration, the stop) crosses a step, so the simulator's response is a
sawtooth in the acceleration and its limit is defined only to the sawtooth's
size. The product reads each phase's peak from the phase's own smooth piece
(``sim_backend.peaks``). Measured in one run, on the shipped study's conditions:

1. **ripple** of ``peak_effort`` over 200 evenly spaced accelerations across
   1.015-1.025 m/s^2 at friction 15 N*m, mass 30 kg: the largest deviation from
   a straight line fitted over the interval, for the product's read-out and for
   the plain largest sample of the same runs' traces (the baseline). Target
   <= 0.005 N;
2. the same for the coupled model's ``peak_tau_max_hobm`` over motion times
   2.00-2.02 s (the shipped coupled study's conditions, mass 25 kg);
3. **time step**: the simulator's 120 N limit at (15, 30) and (30, 30) found by
   brentq on the simulator at the study's 2 ms step and at 1 ms; target: they
   differ by less than 0.05 %.

The physics checks (modes, energy, the nonlinear replay, Pinocchio) are tests:
``python -m pytest tests/sim tests/coupled``.

Run: ``python benchmarks/bench_smooth_responses.py``
"""

from __future__ import annotations

import time
import tomllib
from pathlib import Path

import numpy as np
from scipy import optimize

from sim_backend.cable_lift import CableLiftBackend
from sim_backend.coupled import CoupledBackend

REPO = Path(__file__).resolve().parents[1]


def _ripple(x: np.ndarray, y: np.ndarray) -> float:
    return float(np.abs(y - np.polyval(np.polyfit(x, y, 1), x)).max())


def _cable_fixed() -> dict:
    st = tomllib.loads((REPO / "studies" / "cable_lift_ccd.toml").read_text())
    return {**st["model"], **st["trajectory"]}


def cable_ripple() -> tuple[float, float]:
    m = CableLiftBackend()
    p = m.prepare({**_cable_fixed(), "friction": 15.0, "payload_mass": 30.0})
    acc = np.linspace(1.015, 1.025, 200)
    outs = m.run_batch(p, [{"acceleration": float(a)} for a in acc], nthread=2, traces=True)
    new = np.array([o.responses["peak_effort"] for o in outs])
    old = np.array([np.linalg.norm(o.extra["trace"][["fx", "fy", "fz"]].to_numpy(), axis=1).max()
                    for o in outs])
    return _ripple(acc, new), _ripple(acc, old)


def coupled_ripple() -> tuple[float, float]:
    st = tomllib.loads((REPO / "studies" / "coupled_torques.toml").read_text())
    m = CoupledBackend()
    p = m.prepare({**st["model"], **st["trajectory"], "payload_mass": 25.0, "hobm_base_dx": 0.0})
    tf = np.linspace(2.0, 2.02, 100)
    outs = m.run_batch(p, [{"t_final": float(x)} for x in tf], nthread=1, traces=True)
    new = np.array([o.responses["peak_tau_max_hobm"] for o in outs])
    cols = [f"tau{i}_hobm" for i in range(1, 7)]
    old = np.array([np.abs(o.extra["trace"][cols].to_numpy()).max() for o in outs])
    return _ripple(tf, new), _ripple(tf, old)


def simulator_limit(friction: float, mass: float, timestep: float) -> float:
    m = CableLiftBackend()
    p = m.prepare({**_cable_fixed(), "friction": friction, "payload_mass": mass, "timestep": timestep})

    def g(a):
        return m.run_batch(p, [{"acceleration": float(a)}])[0].responses["peak_effort"] - 120.0

    a = np.linspace(0.6, 2.0, 15)
    y = np.array([g(x) for x in a])
    k = int(np.flatnonzero(y > 0)[0])
    return optimize.brentq(g, a[k - 1], a[k], xtol=1e-9)


def main() -> None:
    t0 = time.perf_counter()
    new, old = cable_ripple()
    print(f"cable lift peak_effort ripple over 1.015-1.025 m/s^2 (friction 15 N*m, mass 30 kg), 200 runs:")
    print(f"  largest sample (baseline): {old:.5f} N")
    print(f"  phase-piece read-out:      {new:.5f} N   ({new / old:.3f} x the baseline; target <= 0.005 N)")
    new, old = coupled_ripple()
    print("coupled peak_tau_max_hobm ripple over motion time 2.00-2.02 s (mass 25 kg), 100 runs:")
    print(f"  largest sample (baseline): {old:.6f} N*m")
    print(f"  corner read-out:           {new:.6f} N*m ({new / old:.2e} x the baseline)")
    print("simulator's 120 N acceleration limit, 2 ms and 1 ms time step (brentq, xtol 1e-9):")
    for f in (15.0, 30.0):
        l2, l1 = simulator_limit(f, 30.0, 0.002), simulator_limit(f, 30.0, 0.001)
        print(f"  friction {f:g} N*m, mass 30 kg: {l2:.6f} / {l1:.6f} m/s^2, "
              f"moved {100 * abs(l2 - l1) / l1:.4f} % (target < 0.05 %)")
    print(f"({time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    main()
