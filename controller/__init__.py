"""The paper's bounding controller: pure code (no file I/O, no global configuration).

Modules: ``gait`` (periodic gait schedule), ``reference`` (SLIP hip law, pitch reference, impulse plan),
``qp`` (the force QP, PIQP), ``swing`` (cycloid swing, Raibert footholds), ``kinematics`` (Pinocchio foot
kinematics, the compiled chain kinematics, MuJoCo/Pinocchio state conversion, closed-form leg FK/IK),
``bounding`` (the controller), ``protocol`` (run protocol, failure criteria), ``compiled`` (the per-tick
arithmetic, numba).
"""
