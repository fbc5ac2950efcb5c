"""The Unitree A1: one description (``a1.urdf``) turned into a MuJoCo plant and a Pinocchio model."""

from robot.constants import FOOT_NAMES, JOINT_NAMES, LEGS, TOTAL_MASS
from robot.model import (
    MujocoIndex,
    build_mujoco_model,
    build_mujoco_spec,
    build_pinocchio_model,
    load_description,
)

__all__ = [
    "FOOT_NAMES",
    "JOINT_NAMES",
    "LEGS",
    "TOTAL_MASS",
    "MujocoIndex",
    "build_mujoco_model",
    "build_mujoco_spec",
    "build_pinocchio_model",
    "load_description",
]
