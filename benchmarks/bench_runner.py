"""Benchmark of the DOE engine's overhead and of a whole ``doe run``.

1. A 1000-run study of the cable-lift backend (10 x 10 x 10 full factorial over
   the ranges of ``studies/cable_lift_ccd.toml``): the ``simulate`` phase of
   :func:`doe.campaign.run.run_campaign` (store keys, chunking, commits, progress)
   against a plain batched ``mujoco.rollout`` of the same runs on the same
   cores, measured in the same process, interleaved, best of ``--repeat``.
   Target: ratio <= 1.1.
2. The end-to-end time of ``doe run studies/cable_lift_ccd.toml`` in a fresh
   folder, with its phase breakdown from ``timings.json``.

It prints figures; it is not a test. Run: ``python benchmarks/bench_runner.py``.
"""

from __future__ import annotations

import argparse
import copy
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]

STUDY_1000 = """\
[study]
name = "bench_1000"
model = "cable_lift_hobm"

[[factors]]
name = "friction"
units = "N*m"
low = 15.0
high = 45.0

[[factors]]
name = "mass"
units = "kg"
parameter = "payload_mass"
low = 20.0
high = 40.0

[[factors]]
name = "acceleration"
units = "m/s^2"
low = 0.75
high = 2.25

[design]
type = "full-factorial"
levels = 10

[model]
lwr_base = [2.1, 0.3, 0.8]     # a base from which the LWR reaches the whole path

[trajectory]
start = [1.3, 1.2, 1.0]
end = [2.3, -0.6, 1.0]
cruise_speed = 1.0
dwell = 3.0

[[responses]]
name = "peak_effort"

[analysis]
validation_runs = 0
fit = false
"""


def plain_rollout(plan, workers: int) -> tuple[float, int]:
    """Simulate the plan's runs with mujoco.rollout alone; return (seconds, steps).

    The same compiled model, per-run friction and balancer tension, initial
    joint angles and mocap path as the backend uses, one ``Rollout.rollout``
    call per run length (runs of one acceleration share their length), no
    result store, no response extraction.
    """
    import mujoco
    from mujoco import rollout

    from doe.design import points_for_model
    from sim_backend import cable_lift as cl

    prep = plan.prepared
    runs = []
    for p in points_for_model(plan.natural, plan.study.factors):
        v = cl.resolve({**prep.fixed, **p})
        runs.append((v, cl.move_of(v), cl.check_path(v)))
    model = cl._compiled(cl._structural_key(runs[0][0]))
    dt = model.opt.timestep
    groups: dict[int, list] = {}
    for r in runs:
        groups.setdefault(cl._nsample(r[1], dt), []).append(r)
    datas = [mujoco.MjData(model) for _ in range(workers)]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    size = mujoco.mj_stateSize(model, spec)

    t0 = time.perf_counter()
    steps = 0
    with rollout.Rollout(nthread=workers) as ro:
        for nstep, members in groups.items():
            t = np.arange(nstep) * dt
            models, state, control = [], np.empty((len(members), size)), np.empty((len(members), nstep, 3))
            d = datas[0]
            for i, (v, move, q0) in enumerate(members):
                m = copy.copy(model)
                m.dof_frictionloss[:] = (v["friction1"], v["friction2"])
                m.actuator_biasprm[0, 0] = -v["payload_mass"] * v["gravity"]
                models.append(m)
                control[i] = move.sample(t)[0]
                mujoco.mj_resetData(m, d)
                d.qpos[:] = q0
                d.mocap_pos[0] = control[i, 0]
                mujoco.mj_getState(m, d, state[i], spec)
            ro.rollout(models, datas, state, control,
                       control_spec=mujoco.mjtState.mjSTATE_MOCAP_POS, nstep=nstep)
            steps += nstep * len(members)
    return time.perf_counter() - t0, steps


def engine_simulate(study_path: Path, workers: int) -> tuple[float, int]:
    """The simulate phase of run_study in a fresh folder; return (seconds, steps)."""
    from doe.pipeline import run_study

    with tempfile.TemporaryDirectory() as tmp:
        s = run_study(study_path, out=Path(tmp) / "out", workers=workers)
    return s.timings["phases"]["simulate"], s.timings["steps_simulated"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=None, help="threads (default: all cores)")
    ap.add_argument("--repeat", type=int, default=2, help="interleaved repetitions (best of)")
    ap.add_argument("--skip-e2e", action="store_true", help="only the overhead comparison")
    args = ap.parse_args(argv)

    from doe.campaign.plan import prepare_design
    from doe.campaign.run import default_workers

    workers = args.workers or default_workers()
    with tempfile.TemporaryDirectory() as tmp:
        study = Path(tmp) / "bench_1000.toml"
        study.write_text(STUDY_1000)
        plan = prepare_design(study)
        plain, engine = [], []
        for _ in range(args.repeat):
            plain.append(plain_rollout(plan, workers))
            engine.append(engine_simulate(study, workers))
        (tp, sp), (te, se) = min(plain), min(engine)
        print(f"1000-run study, {workers} thread(s), best of {args.repeat}:")
        print(f"  plain mujoco.rollout : {tp:7.3f} s  ({sp} steps, {tp / sp * 1e6:.2f} us/step)")
        print(f"  doe simulate phase   : {te:7.3f} s  ({se} steps, {te / se * 1e6:.2f} us/step)")
        print(f"  ratio                : {te / tp:7.3f}  (target <= 1.10)")

    if not args.skip_e2e:
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [sys.executable, "-m", "doe", "run", str(REPO / "studies" / "cable_lift_ccd.toml"),
                   "--out", str(Path(tmp) / "ccd"), "--quiet", "--workers", str(workers)]
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp)
            wall = time.perf_counter() - t0
            print(f"doe run studies/cable_lift_ccd.toml: {wall:.2f} s wall, exit {proc.returncode}")
            if proc.returncode != 0:
                print("  " + (proc.stderr.strip().splitlines() or ["(no message)"])[-1])
            else:
                t = json.loads((Path(tmp) / "ccd" / "timings.json").read_text())
                for k, v in t["phases"].items():
                    print(f"  {k:12s} {v:8.3f} s")
                print(f"  runs simulated {t['runs_simulated']}, steps {t['steps_simulated']}, "
                      f"workers {t['workers']}; notes: {'; '.join(t['notes']) or '-'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
