"""Smoke check: build both engines from the description, check they agree, hold the stand pose (the smoke
stage, ``pipeline.stages.smoke``, writes its metrics: model name and masses, stand-height drift, deepest
foot penetration)."""

from __future__ import annotations

import mujoco
import numpy as np

from controller.kinematics import FootKinematics
from robot.constants import MODEL_NAME
from robot.model import MujocoIndex, build_mujoco_model, build_pinocchio_model, reset_to_stand


def check(timestep: float, seconds: float) -> dict:
    model = build_mujoco_model(timestep=timestep)
    data = mujoco.MjData(model)
    index = MujocoIndex.from_model(model)
    kin = FootKinematics(build_pinocchio_model())
    reset_to_stand(model, data, index, height=0.4)
    heights, deepest = [], 0.0
    for _ in range(int(seconds / timestep)):
        mujoco.mj_step(model, data)
        heights.append(float(data.qpos[2]))
        if data.ncon:
            deepest = max(deepest, -float(data.contact.dist[: data.ncon].min()))
    mujoco.mj_forward(model, data)
    q, v = kin.state_map.mujoco_to_pinocchio(data.qpos, data.qvel)
    kin.update(q, v)
    settled = np.array(heights[len(heights) // 2 :])
    return {
        "model": MODEL_NAME,
        "mass_mujoco_kg": float(model.body_mass.sum()),
        "mass_pinocchio_kg": kin.mass,
        "foot_position_mismatch_m": float(np.abs(kin.positions - data.site_xpos[index.foot_site]).max()),
        "stand_height_m": settled[-1],
        "stand_height_range_m": float(settled.max() - settled.min()),
        "deepest_penetration_m": deepest,
        "finite": bool(np.isfinite(data.qpos).all()),
    }
