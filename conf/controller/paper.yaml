# The paper's stance law exactly as the authors' code has it (docs/sources.md): the PD on the
# desired hip position and velocity (no eq. 2 rate fed forward: v_des,z = 0), b_d = [m (a - g); R I R^T alpha],
# their gain schedule, QP weights W1, W2, W3, alpha, beta and 13.4 kg model, their pitch reference, the
# tanh force ramp (c = 5), the swing law without this project's additions (no early-touchdown hold, no
# foothold offsets, the swing aimed at the ground).  Friction 0.6 on every foot (the paper's; the code has
# 0.4 front, 0.6 rear: docs/sources.md, "Decisions" 4).  reports/faithful.md reports where it is faithful and why it fails.
stance_law: authors
mass: 13.4
force_ramp: 5.0
pd: {hip_height_feedforward: false}
pitch: {law: authors, scale: 1.0}
qp: {wrench: [20.0, 20.0, 50.0, 450.0, 450.0, 450.0], force: [10.0, 10.0, 4.0], smoothness: 3.0, alpha: 0.001, beta: 0.1, friction: 0.6, torque_limit: null, min_normal_force: 0.0}
swing: {early_contact_phase: null, touchdown_height: 0.0, foothold_offset_front: 0.0, foothold_offset_rear: 0.0}
