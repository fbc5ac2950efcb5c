"""The Unitree A1: one description (``a1.urdf``) turned into a MuJoCo plant and a Pinocchio model.

Modules: ``constants`` (the description's numbers, joint and foot names), ``legs`` (closed-form leg
kinematics), ``model`` (the URDF, the MuJoCo model and the Pinocchio model built from it), ``actuator`` (the
A1's joint motors: envelope, friction, electrical power), ``schema`` (the typed-dataclass helpers every
configuration section is written with).  Importing the package loads none of them: ``robot.schema`` and
``robot.constants`` load without MuJoCo or Pinocchio.
"""
