from __future__ import annotations

import mujoco
import pytest

import pipeline  # noqa: F401  (first: it pins the BLAS before anything loads numpy)
from controller.kinematics import FootKinematics
from robot.model import MujocoIndex, build_mujoco_model, build_pinocchio_model


@pytest.fixture(scope="module")
def mj():
    model = build_mujoco_model()
    return model, mujoco.MjData(model), MujocoIndex.from_model(model)


@pytest.fixture(scope="module")
def kin():
    return FootKinematics(build_pinocchio_model())


@pytest.fixture(autouse=True, scope="session")
def _warm_starts_in_a_temporary_folder(tmp_path_factory):
    """Sweeps under test keep their warm starts (pipeline.study.warmstart) out of the project's cache."""
    from pipeline.study import warmstart

    saved = warmstart.WARM_DIR
    warmstart.WARM_DIR = tmp_path_factory.mktemp("warm_start")
    yield
    warmstart.WARM_DIR = saved
