"""Throughput of the cable-lift runner against plain MuJoCo, measured in one run.

Three ways to simulate the same N runs of the cable-lift HOBM (a friction x
acceleration x mass grid, each with its own friction, balancer tension and
payload path), on the same cores:

1. ``CableLiftBackend.run_batch``: what ``doe run`` uses (mujoco.batch.Batch,
   per-run fields, efforts and peaks computed, runs cropped to their own length);
2. plain ``mujoco.rollout.rollout`` over per-run model copies with the same
   controls and the same number of steps, returning raw sensor data only: the
   baseline the runner should stay within 10 % of (ratio >= 0.9);
3. a plain Python ``mj_step`` loop on one thread, on a subsample, per step.

Usage: ``python benchmarks/bench_simulate.py [--runs 400] [--threads 2]``.
It prints steps/s of each and the ratios; it asserts nothing.
"""

from __future__ import annotations

import argparse
import copy
import os
import time

import mujoco
import mujoco.rollout
import numpy as np

from sim_backend import cable_lift, cable_lift_batch
from sim_backend.cable_lift import CableLiftBackend


def _points(n: int) -> list[dict]:
    rng = np.random.default_rng(0)
    return [
        {"friction": float(f), "acceleration": float(a), "payload_mass": float(m)}
        for f, a, m in zip(rng.uniform(5, 45, n), rng.uniform(0.5, 2.5, n), rng.uniform(20, 40, n))
    ]


def plain_rollout(prepared, points: list[dict], threads: int, repeat: int = 3) -> tuple[float, int]:
    """The physics floor: best seconds of plain ``mujoco.rollout`` of ``points``, and its steps.

    The same runs as ``run_batch`` (per-run model copies with the runs' friction,
    damping and payload, the same controls and step counts, the runner's chunks)
    returning raw data only; everything else is prepared before the clock starts.
    """
    resolved = [cable_lift.resolve({**prepared.fixed, **p}) for p in points]
    model = cable_lift._compiled(cable_lift._structural_key(resolved[0]))
    dt = model.opt.timestep
    moves = [cable_lift.move_of(v) for v in resolved]
    order = sorted(range(len(points)), key=lambda i: (cable_lift_batch._nsample(moves[i], dt), i))
    chunks = [order[c : c + cable_lift.CHUNK] for c in range(0, len(order), cable_lift.CHUNK)]
    prepared_chunks = []
    simulated_steps = 0
    for chunk in chunks:
        nstep = max(cable_lift_batch._nsample(moves[i], dt) for i in chunk)
        t = np.arange(nstep) * dt
        models, states, controls = [], [], []
        for i in chunk:
            v = resolved[i]
            m = copy.copy(model)
            m.dof_frictionloss[:] = (v["friction1"], v["friction2"])
            m.dof_damping[:] = (v["damping1"], v["damping2"])
            m.actuator_biasprm[0, 0] = -v["payload_mass"] * v["gravity"]
            d = mujoco.MjData(m)
            d.qpos[:] = cable_lift.check_path(v)
            d.mocap_pos[0] = v["start"]
            state = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS))
            mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
            models.append(m)
            states.append(state)
            controls.append(moves[i].sample(t)[0])
        simulated_steps += nstep * len(chunk)
        prepared_chunks.append((models, np.array(states), np.array(controls), nstep))
    datas = [mujoco.MjData(model) for _ in range(threads)]
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for models, states, controls, nstep in prepared_chunks:
            mujoco.rollout.rollout(
                models, datas, states, controls,
                control_spec=mujoco.mjtState.mjSTATE_MOCAP_POS, nstep=nstep,
            )
        best = min(best, time.perf_counter() - t0)
    return best, simulated_steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=400)
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    backend = CableLiftBackend()
    prepared = backend.prepare({})
    points = _points(args.runs)

    # --- the runner ------------------------------------------------------------
    backend.run_batch(prepared, points[:4], nthread=args.threads)  # compile + warm up
    best_runner = np.inf
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        outs = backend.run_batch(prepared, points, nthread=args.threads)
        best_runner = min(best_runner, time.perf_counter() - t0)
    own_steps = sum(o.steps for o in outs)

    # --- plain rollout of the same runs (same chunks, same step counts) ----------
    best_rollout, simulated_steps = plain_rollout(prepared, points, args.threads, args.repeat)
    resolved = [cable_lift.resolve({**prepared.fixed, **p}) for p in points]
    model = cable_lift._compiled(cable_lift._structural_key(resolved[0]))
    dt = model.opt.timestep
    moves = [cable_lift.move_of(v) for v in resolved]
    order = sorted(range(len(points)), key=lambda i: (cable_lift_batch._nsample(moves[i], dt), i))

    # --- plain Python loop, one thread ----------------------------------------------
    sub = order[:: max(1, len(order) // 8)]
    steps_loop = 0
    t0 = time.perf_counter()
    for i in sub:
        v = resolved[i]
        m = copy.copy(model)
        m.dof_frictionloss[:] = (v["friction1"], v["friction2"])
        m.actuator_biasprm[0, 0] = -v["payload_mass"] * v["gravity"]
        d = mujoco.MjData(m)
        d.qpos[:] = cable_lift.check_path(v)
        n = cable_lift_batch._nsample(moves[i], dt)
        pos = moves[i].sample(np.arange(n) * dt)[0]
        for k in range(n):
            d.mocap_pos[0] = pos[k]
            mujoco.mj_step(m, d)
        steps_loop += n
    loop_rate = steps_loop / (time.perf_counter() - t0)

    runner_rate = simulated_steps / best_runner
    rollout_rate = simulated_steps / best_rollout
    print(f"runs: {len(points)}, threads: {args.threads}, steps simulated: {simulated_steps} "
          f"({own_steps} inside the runs' own cycles)")
    print(f"runner (Batch, efforts + peaks) : {best_runner:8.3f} s  {runner_rate / 1e6:7.3f} Msteps/s")
    print(f"plain mujoco.rollout (raw data) : {best_rollout:8.3f} s  {rollout_rate / 1e6:7.3f} Msteps/s")
    print(f"Python mj_step loop, 1 thread   : {'':8s}    {loop_rate / 1e6:7.3f} Msteps/s  ({len(sub)} runs)")
    print(f"runner / rollout throughput     : {runner_rate / rollout_rate:6.3f}  (target >= 0.9)")
    print(f"runner / Python loop throughput : {runner_rate / loop_rate:6.2f}")


if __name__ == "__main__":
    main()
