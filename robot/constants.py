"""Constants of the Unitree A1 used everywhere: leg order, names, geometry, limits, nominal stand.

Leg order is FR, FL, RR, RL (leg index 0..3); joint index = 3 * leg + {0 hip (abduction), 1 thigh, 2 calf}.
Front pair = legs (0, 1), rear pair = legs (2, 3).  Lengths in m, angles in rad, torques in N m.
Values are the Gazebo xacro model of the paper (docs/sources.md, "The robot's model").
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

LEGS: tuple[str, ...] = ("FR", "FL", "RR", "RL")
LEG_JOINTS: tuple[str, ...] = ("hip", "thigh", "calf")
#: joint names of the model (``FR_hip_joint`` ...) and the short names the logs use (``FR_hip`` ...)
JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}_{j}_joint" for leg in LEGS for j in LEG_JOINTS)
JOINTS: tuple[str, ...] = tuple(f"{leg}_{j}" for leg in LEGS for j in LEG_JOINTS)
FOOT_NAMES: tuple[str, ...] = tuple(f"{leg}_foot" for leg in LEGS)
FOOT_GEOM_NAMES: tuple[str, ...] = tuple(f"{leg}_foot_sphere" for leg in LEGS)
TRUNK_NAME = "trunk"

#: +1 for left legs, -1 for right legs (the xacro's "mirror").
LEG_SIDE: tuple[int, ...] = (-1, 1, -1, 1)
#: +1 for front legs, -1 for rear legs (the xacro's "front_hind").
LEG_FRONT: tuple[int, ...] = (1, 1, -1, -1)

#: Hip (abduction) joint positions in the trunk frame, m.
HIP_X = 0.1805
HIP_Y = 0.047
HIP_OFFSETS = np.array([[HIP_X * f, HIP_Y * s, 0.0] for f, s in zip(LEG_FRONT, LEG_SIDE, strict=True)])
#: Abduction-to-thigh lateral offset (sign: + left), thigh and calf lengths (calf to foot-sphere centre), m.
ABDUCTION_OFFSET = 0.0838
THIGH_LENGTH = 0.2
CALF_LENGTH = 0.2
FOOT_RADIUS = 0.02

#: Model total mass, kg (the xacro model the paper's Gazebo runs spawned).
#: gravity's magnitude, m/s^2 (the world's gravity is (0, 0, -GRAVITY), z up), as the authors' code has it
GRAVITY = 9.81

TOTAL_MASS = 12.777
MODEL_NAME = "a1_xacro_gazebo"

#: Joint limits, identical for every leg: (lower, upper) per joint of a leg, rad.
JOINT_LOWER_LEG = np.array([-0.802851455917, -1.0471975512, -2.69653369433])
JOINT_UPPER_LEG = np.array([0.802851455917, 4.18879020479, -0.916297857297])
JOINT_LOWER = np.tile(JOINT_LOWER_LEG, 4)
JOINT_UPPER = np.tile(JOINT_UPPER_LEG, 4)
TORQUE_LIMIT = 33.5
VELOCITY_LIMIT = 21.0

#: Nominal stand pose of the authors' FixedStand state, per leg (hip, thigh, calf), rad.
STAND_POSE_LEG = np.array([0.0, 0.67, -1.509])
STAND_POSE = np.tile(STAND_POSE_LEG, 4)
#: Joint PD gains of the FixedStand state in simulation (docs/sources.md, "Start-up and stand").
STAND_KP_LEG = np.array([180.0, 180.0, 300.0])
STAND_KD_LEG = np.array([8.0, 8.0, 15.0])

DESCRIPTION_PATH: Path = Path(__file__).with_name("a1.urdf")
