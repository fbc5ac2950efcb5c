from __future__ import annotations

import mujoco
import pytest

from controller.kinematics import FootKinematics
from robot.model import MujocoIndex, build_mujoco_model, build_pinocchio_model


@pytest.fixture(scope="module")
def mj():
    model = build_mujoco_model()
    return model, mujoco.MjData(model), MujocoIndex.from_model(model)


@pytest.fixture(scope="module")
def kin():
    return FootKinematics(build_pinocchio_model())
