"""A MuJoCo model's mechanical energy at a state, for the power-balance tests of the robot models."""

from __future__ import annotations

import mujoco
import numpy as np

G = 9.81  # [m/s^2]: the models' gravity


def energy(model: mujoco.MjModel, qpos, qvel, with_gravity: bool) -> float:
    """Kinetic energy 1/2 q'^T M q' from MuJoCo's mass matrix, plus sum m g z of the bodies' centres [J]."""
    d = mujoco.MjData(model)
    d.qpos[:] = qpos
    d.qvel[:] = qvel
    mujoco.mj_forward(model, d)
    mm = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, d, mm)
    e = 0.5 * qvel @ mm @ qvel
    if with_gravity:
        e += G * float(model.body_mass @ d.xipos[:, 2])
    return e
