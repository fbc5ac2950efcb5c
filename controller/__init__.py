"""The paper's bounding controller: pure code (no file I/O, no global configuration).

Modules: ``kinematics`` (Pinocchio foot kinematics, MuJoCo/Pinocchio state conversion, closed-form leg
FK/IK).
"""
