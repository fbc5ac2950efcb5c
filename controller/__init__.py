"""The study's quadruped controllers: pure code (no file I/O, no global configuration).

Modules: ``gait`` (the periodic gait schedule), ``stance`` (eq. 2's hip law, the pitch references, the
impulse plan, the authors' stance law), ``srb`` (the single rigid body and its compiled model), ``mpc``
(the convex MPC over the stride), ``qp`` (the force QP, PIQP), ``piqp_build`` (which PIQP build runs),
``swing`` (the cycloid swing, neutral-point footholds, the actuator feed-forward), ``kinematics`` (Pinocchio
foot kinematics and the compiled chain kinematics), ``linalg`` (small compiled linear algebra),
``bounding`` (the controller and its compiled tick), ``protocol`` (the run protocol, failure criteria).
"""
