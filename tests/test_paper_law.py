"""The paper's stance law (conf/controller/paper.yaml) against the formulas of docs/sources.md
written out here independently: eq. 2's hip height (section 2.2), the desired COM and velocity (2.3), the
PD accelerations with their clamps, the orientation law (2.4), the gain schedule (2.5) and
b_d = [m (a - g); R I R^T alpha] (section 3); and the documented change "weight"."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from controller.bounding import TICK, ControllerParams
from controller.gait import Gait, gait_phase
from controller.kinematics import ChainKinematics
from controller.stance import REFERENCE, authors_stance, references
from pipeline.study.config import study_from_config
from pipeline.study.params import composed
from robot.constants import FOOT_RADIUS, STAND_POSE
from robot.model import build_pinocchio_model

HIP_X = 0.1805


@pytest.fixture(scope="module")
def paper() -> ControllerParams:
    return study_from_config(composed()).paper_law.controller


def log_map(r: np.ndarray) -> np.ndarray:
    return Rotation.from_matrix(r).as_rotvec()


def state_at(rng):
    chain = ChainKinematics(build_pinocchio_model())
    qpos = np.zeros(19)
    qpos[:3] = (0.3, 0.02, 0.31)
    qpos[3:7] = Rotation.from_euler("zyx", [0.05, 0.08, -0.02]).as_quat(scalar_first=True)
    qpos[7:] = np.array(STAND_POSE) + rng.normal(scale=0.05, size=12)
    qvel = rng.normal(scale=0.3, size=18)
    qvel[0] = 0.45
    state, _ = chain.state(qpos, qvel)
    return state


@pytest.mark.parametrize("phase_time, late", [(0.01, False), (0.07, True)])
def test_the_paper_law_is_the_formulas_of_the_sources(paper, phase_time, late):
    assert paper.stance_law == "authors" and paper.mass == 13.4 and paper.qp.alpha == 0.001
    assert paper.qp.wrench == (20, 20, 50, 450, 450, 450) and paper.qp.force == (10, 10, 4)
    rng = np.random.default_rng(3)
    state = state_at(rng)
    s = state[0]
    dt, speed, pitch_cmd = 0.002, 0.5, 0.07
    gait = Gait(0.4, 0.5, 0.26).periodic()
    law = paper.stance_record(dt, FOOT_RADIUS)
    refs = np.zeros(1, REFERENCE)
    r = refs[0]
    r["window_x0"], r["window_x1"], r["window_y"], r["hip_x"] = 0.05, 0.01, 0.05, HIP_X
    references(state, refs, speed, dt, pitch_cmd, 0.0)
    tick = np.zeros(1, TICK)
    t = phase_time  # gait time: front stance since 0
    gait_phase(gait.record, t, tick)
    authors_stance(state, tick, refs, gait.record, law, False, t, speed)

    # --- the formulas, independently
    R, p, v, w = s["rotation"], s["position"], s["velocity"], s["omega"]
    t_s, t_st = t, 0.4 * 0.26
    z_hip = -(0.01 + 0.0025 * speed) * math.sin(math.pi * t_s / t_st) + (0.30 - 0.01 * speed)
    assert tick[0]["hip_height_ref"] == pytest.approx(z_hip)
    hip_des = np.array([r["hip_targets"][0, 0], r["hip_targets"][0, 1], z_hip + FOOT_RADIUS])
    p_des = hip_des + R @ np.array([-HIP_X, 0, 0])
    v_cmd = np.array([speed * math.cos(r["yaw"]), speed * math.sin(r["yaw"]), 0.0])
    v_des = v_cmd + np.cross(w, R @ np.array([-HIP_X, 0, 0]))
    v_des[2] = 0.0  # no eq. 2 rate fed forward
    v_des[0] = np.clip(v_des[0], v[0] - 1.9, v[0] + 1.9)
    v_des[1] = np.clip(v_des[1], v[1] - 0.2, v[1] + 0.2)
    # gain schedule (counter > 2000 rows; "late" once FL's stance phase passes 0.39)
    if late:
        kpp, kdp, kpw, kdw = (150, 70, 200), (20, 20, 30), (400, 800, 400), (50, 50, 50)
    else:
        kpp, kdp, kpw, kdw = (70, 70, 70), (20, 20, 20), (400, 100, 400), (50, 10, 50)
    assert (tick[0]["leg_phase"][1] > 0.39) == late
    a = np.array(kpp) * (p_des - p) + np.array(kdp) * (v_des - v)
    a = np.clip(a, [-70, -50, -90], [70, 50, 90])
    yaw = r["yaw"]
    Rd = Rotation.from_euler("ZY", [yaw, pitch_cmd]).as_matrix()  # Rz(psi) Ry(theta), section 2.4
    alpha = np.array(kpw) * log_map(Rd @ R.T) + np.array(kdw) * (np.zeros(3) - w)
    alpha = np.clip(alpha, [-160, -660, -160], [160, 660, 160])
    I_b = np.diag([0.132, 0.3475, 0.3775])
    b_d = np.r_[13.4 * (a - np.array([0, 0, -9.81])), R @ I_b @ R.T @ alpha]
    np.testing.assert_allclose(tick[0]["wrench"], b_d, rtol=1e-9, atol=1e-9)


def test_the_weight_change_divides_gravity_by_the_support_fraction(paper):
    import dataclasses

    rng = np.random.default_rng(4)
    state = state_at(rng)
    gait = Gait(0.3, 0.5, 0.26).periodic()  # two flights of 0.2 T: support 0.6
    refs = np.zeros(1, REFERENCE)
    refs[0]["window_x0"], refs[0]["window_y"], refs[0]["hip_x"] = 0.05, 0.05, HIP_X
    references(state, refs, 0.5, 0.002, 0.0, 0.0)
    out = []
    for change in (False, True):
        authors = dataclasses.replace(paper.authors, gravity_over_support=change)
        law = dataclasses.replace(paper, authors=authors).stance_record(0.002, FOOT_RADIUS)
        tick = np.zeros(1, TICK)
        gait_phase(gait.record, 0.01, tick)
        authors_stance(state, tick, refs, gait.record, law, False, 0.01, 0.5)
        out.append(tick[0]["wrench"].copy())
    assert out[1][2] - out[0][2] == pytest.approx(13.4 * 9.81 * (1 / 0.6 - 1))
    np.testing.assert_allclose(np.delete(out[1], 2), np.delete(out[0], 2))
