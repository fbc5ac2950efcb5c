# The reference controller: the convex MPC stance law (controller/mpc.py) with the paper's eq. 2 and the
# commanded speed as references; its force plan distributed over the stance feet within each leg's
# torque limit (controller/qp.py).  No tanh force ramp (the plan shapes each stance's force).  The pitch
# reference: a level trunk (pitch.scale 0; 1: the free oscillation the gait's stance impulses drive), weighed
# softly (mpc.pitch_weight 20 / rad^2).  The plan's forces weighed at 5e-4 per N^2 (mpc.force_weight): the
# settings the faithful map chose (docs/controller_experiments.md, "The pitch behaviour and choosing the MPC's weights").  Each end's
# hip reference corrected by the integral of its measured stance-hip error (mpc.hip_integral_gain 10 / s),
# the pitch rate at each touchdown weighed (mpc.touchdown_rate_weight 1), the swing's trapezoid profile
# (docs/controller_experiments.md, "Holding the hips at speed").  A force per foot in the plan (mpc.groups
# feet: the plan rolls the trunk, which a pair's one force cannot), the speed integral within 1 m/s, and
# the swing joints' speed governed at 18 rad/s, 3 below the A1's limit (docs/controller_experiments.md,
# "A force per foot").  On the A1's actuator: the hip integral within 6 cm (the single rigid body of the
# plan misses the legs' reflected rotor inertia, and at 2.5 m/s the stance hip sagged 1.1 cm with the
# integral held at 3 cm), and the swing's feed-forward compensating the actuator (controller/swing.py).
stance_law: mpc
force_ramp: 0.0
pitch: {law: impulse, scale: 0.0}
stance_joint_target: commanded
impulse: {pitch_freedom: 1.0, max_pitch_amplitude: null}
qp: {wrench: [100.0, 100.0, 100.0, 100.0, 100.0, 100.0], alpha: 0.05, beta: 0.0, torque_limit: 32.8, min_normal_force: 15.0, friction: 0.5}
mpc: {friction: 0.45, min_load: 40.0, hip_height_weight: 3.0e5, force_weight: 5.0e-4, hip_integral_gain: 10.0, touchdown_rate_weight: 1.0,
      groups: feet, speed_integral_limit: 1.0, hip_integral_limit: 0.06}
swing: {torque_budget: 24.0, gain_ramp: 0.02, foothold_offset_front: -0.03, touchdown_speed: 0.45, touchdown_servo: 0.5, profile: trapezoid, step_acceleration: 55.0,
        joint_speed_limit: 18.0}
