# Composed from conf/ by python -m pipeline.study.params with the overrides trajopt.gaits=[bound,trot] trajopt.measures=[cot] trajopt.smoothing_gaits=[] trajopt.anchor.gaits=[] trajopt.tracking.gaits=[] trajopt.tracking.measure=cot; do not edit by hand.
schema: schema-e191887e7340
speed: 0.5
robot:
  name: a1_xacro_gazebo
gait:
  duty_factor: 0.22
  phase_shift: 0.5
  stride_duration: 0.22
  pattern: bound
  lead: 0.0
controller:
  mass: 12.777
  inertia:
  - 0.132
  - 0.3475
  - 0.3775
  stance_law: mpc
  qp:
    wrench:
    - 100.0
    - 100.0
    - 100.0
    - 100.0
    - 100.0
    - 100.0
    force:
    - 10.0
    - 10.0
    - 4.0
    smoothness: 3.0
    alpha: 0.05
    beta: 0.0
    friction: 0.5
    torque_limit: 32.8
    min_normal_force: 15.0
  slip:
    a1: 0.01
    a2: 0.0025
    a3: 0.3
    a4: 0.01
  pitch:
    law: impulse
    scale: 0.0
    mean_pitch: 0.0
  swing:
    step_height: 0.08
    step_speed: null
    step_acceleration: 55.0
    k_forward_front: 0.005
    k_forward_rear: 0.001
    k_lateral: 0.005
    touchdown_height: 0.003
    touchdown_speed: 0.45
    touchdown_servo: 0.5
    profile: trapezoid
    gain_ramp: 0.02
    trim_limit: 0.02
    foothold_offset_front: -0.03
    foothold_offset_rear: -0.04
    kp_cartesian: 400.0
    kd_cartesian: 10.0
    joint_kp:
    - 70.0
    - 100.0
    - 90.0
    joint_kd:
    - 5.0
    - 5.0
    - 5.0
    early_contact_phase: 0.75
    torque_budget: 24.0
    joint_speed_limit: 18.0
    actuator_feedforward: true
  pd:
    early_stance:
      kp_position:
      - 70.0
      - 70.0
      - 70.0
      kd_position:
      - 20.0
      - 20.0
      - 20.0
      kp_orientation:
      - 400.0
      - 100.0
      - 400.0
      kd_orientation:
      - 50.0
      - 10.0
      - 50.0
    front_late_stance:
      kp_position:
      - 150.0
      - 70.0
      - 200.0
      kd_position:
      - 20.0
      - 20.0
      - 30.0
      kp_orientation:
      - 400.0
      - 800.0
      - 400.0
      kd_orientation:
      - 50.0
      - 50.0
      - 50.0
    rear_late_stance:
      kp_position:
      - 70.0
      - 70.0
      - 70.0
      kd_position:
      - 20.0
      - 20.0
      - 20.0
      kp_orientation:
      - 400.0
      - 800.0
      - 400.0
      kd_orientation:
      - 50.0
      - 50.0
      - 50.0
    late_stance_phase: 0.39
    linear_acceleration_limit:
    - 70.0
    - 50.0
    - 90.0
    angular_acceleration_limit:
    - 160.0
    - 660.0
    - 160.0
    hip_height_feedforward: true
  impulse:
    profile_exponent: 0.5
    pitch_freedom: 1.0
    max_pitch_amplitude: null
    share_gain: 1.5
    share_max: 0.3
    pitch_force_kp: 100.0
    pitch_force_kd: 10.0
  authors:
    velocity_window:
    - 1.9
    - 0.2
    gravity_over_support: false
  mpc:
    horizon_strides: 1.0
    steps: 20
    period_ticks: 6
    aligned: true
    solve_offset: 0
    hip_height_weight: 300000.0
    pitch_weight: 20.0
    pitch_rate_weight: 0.5
    roll_weight: 2000.0
    yaw_weight: 2000.0
    roll_rate_weight: 5.0
    yaw_rate_weight: 5.0
    speed_weight: 300.0
    lateral_speed_weight: 300.0
    vertical_speed_weight: 1.0
    position_weight: 300.0
    lateral_position_weight: 300.0
    force_weight: 0.0005
    friction: 0.45
    max_normal_force: 400.0
    min_load: 40.0
    touchdown_rate_weight: 1.0
    roll_kp: 300.0
    roll_kd: 20.0
    replan_weight: 0.001
    constraint_samples: 4
    torque_limit: 33.0
    speed_integral_gain: 2.0
    speed_integral_limit: 1.0
    hip_integral_gain: 10.0
    hip_integral_limit: 0.06
    rates: momentum
    groups: feet
  hip_x_window:
  - 0.05
  - 0.01
  hip_y_window: 0.05
  force_ramp: 0.0
  stance_joint_kp: 0.8
  stance_joint_kd: 0.8
  stance_joint_target: commanded
sim:
  timestep: 0.0005
  control_dt: 0.002
  latency_ticks: 1
  contact_threshold: 1.0
  mass_scale: 1.0
scene:
  name: flat
  belt_speed: 0.0
  contact:
    foot_friction: 0.6
    body_friction: 0.2
    foot_solref:
    - -200000.0
    - -1000.0
    foot_solimp:
    - 0.95
    - 0.99
    - 0.001
    cone: elliptic
    impratio: 10.0
actuator:
  gear_ratio: 9.1
  rotor_inertia: 0.000121
  coulomb_friction: 0.2
  viscous_damping: 0.01
  torque_constant: 0.113
  winding_resistance: 0.317
  bus_voltage: 21.6
  voltage_limit: true
  torque_noise: 0.0
  seed: 0
protocol:
  stand_time: 0.5
  start_phase: 0.61
  start_speed: 0.1
  ramp_acceleration: 0.5
  hold_time: 2.0
  transition_strides: 5
  settle_strides: 10
  record_strides: 30
  ramp_gait:
    duty_factor: 0.22
    phase_shift: 0.5
    stride_duration: 0.22
    pattern: bound
    lead: 0.0
  push:
  - 0.0
  - 0.0
  push_duration: 0.1
  failure:
    max_tilt_deg: 60.0
    min_height: 0.15
    speed_window: 1.0
    speed_tolerance: 0.3
    speed_tolerance_abs: 0.2
    max_qp_failures: 10
    body_contact: true
sweep:
  speeds:
  - 0.5
  - 1.5
  - 2.5
  duty_factor:
    start: 0.14
    stop: 0.84
    step: 0.02
  phase_shift:
    start: 0.2
    stop: 0.8
    step: 0.02
  stride_duration:
    start: 0.14
    stop: 0.44
    step: 0.02
  workers: 2
  launcher: local
  keep_logs: figures
  power_speed: 0.5
  power_stride_durations:
  - 0.14
  - 0.24
  - 0.36
treadmill:
  speed: 0.5
  duty_factor:
    start: 0.14
    stop: 0.7
    step: 0.04
  phase_shift:
    start: 0.3
    stop: 0.7
    step: 0.04
  stride_duration:
    start: 0.14
    stop: 0.38
    step: 0.04
  workers: 2
  actuator:
    gear_ratio: 9.1
    rotor_inertia: 0.000121
    coulomb_friction: 0.2
    viscous_damping: 0.01
    torque_constant: 0.113
    winding_resistance: 0.317
    bus_voltage: 21.6
    voltage_limit: true
    torque_noise: 0.2
    seed: 0
energetics:
  regeneration: bus
  belt_speed: 0.0
faithful:
  duty_tolerance: 0.02
  phase_tolerance: 0.02
  stride_tolerance: 0.01
  flight_share: 0.95
  flight_margin: 0.01
  speed_tolerance: 0.03
  hip_height_rms: 0.015
  torque_limit: 33.5
  speed_limit: 21.0
  min_strides: 30
paper_law:
  controller:
    mass: 13.4
    inertia:
    - 0.132
    - 0.3475
    - 0.3775
    stance_law: authors
    qp:
      wrench:
      - 20.0
      - 20.0
      - 50.0
      - 450.0
      - 450.0
      - 450.0
      force:
      - 10.0
      - 10.0
      - 4.0
      smoothness: 3.0
      alpha: 0.001
      beta: 0.1
      friction: 0.6
      torque_limit: null
      min_normal_force: 0.0
    slip:
      a1: 0.01
      a2: 0.0025
      a3: 0.3
      a4: 0.01
    pitch:
      law: authors
      scale: 1.0
      mean_pitch: 0.0
    swing:
      step_height: 0.08
      step_speed: null
      step_acceleration: null
      k_forward_front: 0.005
      k_forward_rear: 0.001
      k_lateral: 0.005
      touchdown_height: 0.0
      touchdown_speed: 0.0
      touchdown_servo: 0.0
      profile: cycloid
      gain_ramp: 0.0
      trim_limit: 0.02
      foothold_offset_front: 0.0
      foothold_offset_rear: 0.0
      kp_cartesian: 400.0
      kd_cartesian: 10.0
      joint_kp:
      - 70.0
      - 100.0
      - 90.0
      joint_kd:
      - 5.0
      - 5.0
      - 5.0
      early_contact_phase: null
      torque_budget: null
      joint_speed_limit: null
      actuator_feedforward: true
    pd:
      early_stance:
        kp_position:
        - 70.0
        - 70.0
        - 70.0
        kd_position:
        - 20.0
        - 20.0
        - 20.0
        kp_orientation:
        - 400.0
        - 100.0
        - 400.0
        kd_orientation:
        - 50.0
        - 10.0
        - 50.0
      front_late_stance:
        kp_position:
        - 150.0
        - 70.0
        - 200.0
        kd_position:
        - 20.0
        - 20.0
        - 30.0
        kp_orientation:
        - 400.0
        - 800.0
        - 400.0
        kd_orientation:
        - 50.0
        - 50.0
        - 50.0
      rear_late_stance:
        kp_position:
        - 70.0
        - 70.0
        - 70.0
        kd_position:
        - 20.0
        - 20.0
        - 20.0
        kp_orientation:
        - 400.0
        - 800.0
        - 400.0
        kd_orientation:
        - 50.0
        - 50.0
        - 50.0
      late_stance_phase: 0.39
      linear_acceleration_limit:
      - 70.0
      - 50.0
      - 90.0
      angular_acceleration_limit:
      - 160.0
      - 660.0
      - 160.0
      hip_height_feedforward: false
    impulse:
      profile_exponent: 0.5
      pitch_freedom: 1.0
      max_pitch_amplitude: 0.45
      share_gain: 1.5
      share_max: 0.3
      pitch_force_kp: 100.0
      pitch_force_kd: 10.0
    authors:
      velocity_window:
      - 1.9
      - 0.2
      gravity_over_support: false
    mpc:
      horizon_strides: 1.0
      steps: 20
      period_ticks: 6
      aligned: true
      solve_offset: 0
      hip_height_weight: 200000.0
      pitch_weight: 20.0
      pitch_rate_weight: 0.5
      roll_weight: 2000.0
      yaw_weight: 2000.0
      roll_rate_weight: 5.0
      yaw_rate_weight: 5.0
      speed_weight: 300.0
      lateral_speed_weight: 300.0
      vertical_speed_weight: 1.0
      position_weight: 300.0
      lateral_position_weight: 300.0
      force_weight: 2.0e-05
      friction: 0.6
      max_normal_force: 400.0
      min_load: 0.0
      touchdown_rate_weight: 0.0
      roll_kp: 300.0
      roll_kd: 20.0
      replan_weight: 0.001
      constraint_samples: 4
      torque_limit: 33.0
      speed_integral_gain: 2.0
      speed_integral_limit: 0.5
      hip_integral_gain: 0.0
      hip_integral_limit: 0.03
      rates: momentum
      groups: pairs
    hip_x_window:
    - 0.05
    - 0.01
    hip_y_window: 0.05
    force_ramp: 5.0
    stance_joint_kp: 0.8
    stance_joint_kd: 0.8
    stance_joint_target: still
  ramp_gait:
    duty_factor: 0.4
    phase_shift: 0.5
    stride_duration: 0.26
    pattern: bound
    lead: 0.0
  changes_step: 0.04
ideal_plant:
  actuator:
    gear_ratio: 9.1
    rotor_inertia: 0.0
    coulomb_friction: 0.0
    viscous_damping: 0.0
    torque_constant: 0.113
    winding_resistance: 0.317
    bus_voltage: 21.6
    voltage_limit: false
    torque_noise: 0.0
    seed: 0
gait_check:
  speed: 1.0
  gaits:
  - duty_factor: 0.35
    phase_shift: 0.5
    stride_duration: 0.24
    pattern: pronk
    lead: 0.0
  - duty_factor: 0.4
    phase_shift: 0.5
    stride_duration: 0.3
    pattern: trot
    lead: 0.0
  - duty_factor: 0.5
    phase_shift: 0.5
    stride_duration: 0.3
    pattern: pace
    lead: 0.0
  - duty_factor: 0.22
    phase_shift: 0.5
    stride_duration: 0.22
    pattern: gallop
    lead: 0.08
  - duty_factor: 0.6
    phase_shift: 0.5
    stride_duration: 0.4
    pattern: walk
    lead: 0.25
replicates:
  count: 5
  phase_step: 0.02
  near: 0.1
  solve_offsets: true
  mass_step: 0.02
  push: 2.0
gait_map:
  speeds:
  - 0.25
  - 0.5
  - 0.75
  - 1.0
  - 1.25
  - 1.5
  - 1.75
  - 2.0
  - 2.25
  - 2.5
  - 2.75
  - 3.0
  gaits:
  - bound
  - pronk
  - trot
  - pace
  - gallop
  - walk
  trials_per_parameter: 15
  seed: 0
  screen_strides: null
  prune: true
  prune_every: 3
  measure: cot_electrical
  plant: realistic
  other_plant: true
  clearance: 0.03
  confirm: 3
  neighbour_step: 0.03
  neighbour_stride: 0.04
  polish_steps: 8
  noise_seeds:
  - 1
  - 2
  noise_speeds:
  - 0.5
  - 1.5
  - 2.5
  noise_gaits:
  - bound
  - trot
  hip_check: true
  slice_speeds:
  - 0.5
  - 1.5
  - 2.5
  slice_points: 5
  workers: 2
  check_gaits:
  - bound
  - trot
  check_speeds:
  - 0.5
  - 2.5
  check_points: 1000
  check_seeds: 2
  check_budget: 120
  check_every: 10
  top_ramp_from: 3.0
  top_ramp_gait:
    duty_factor: 0.2
    phase_shift: 0.5
    stride_duration: 0.18
    pattern: bound
    lead: 0.0
  boxes:
    bound:
      duty_factor:
      - 0.14
      - 0.7
      phase_shift:
      - 0.2
      - 0.8
      stride_ticks:
      - 70
      - 220
    pronk:
      duty_factor:
      - 0.2
      - 0.6
      stride_ticks:
      - 70
      - 220
    trot:
      duty_factor:
      - 0.14
      - 0.8
      stride_ticks:
      - 70
      - 300
    pace:
      duty_factor:
      - 0.14
      - 0.8
      stride_ticks:
      - 70
      - 220
    gallop:
      duty_factor:
      - 0.14
      - 0.7
      phase_shift:
      - 0.2
      - 0.8
      lead:
      - 0.04
      - 0.3
      stride_ticks:
      - 70
      - 220
    walk:
      duty_factor:
      - 0.52
      - 0.85
      lead:
      - 0.1
      - 0.4
      stride_ticks:
      - 100
      - 400
  slice_half_width:
    duty_factor: 0.06
    phase_shift: 0.1
    stride_ticks: 20
  edge_band: 0.02
  edge_step: 0.08
  edge_probes: 3
  probe_limits:
    duty_factor:
    - 0.05
    - 0.95
    phase_shift:
    - 0.02
    - 0.98
    lead:
    - 0.04
    - 0.49
    stride_ticks:
    - 40
    - 400
trajopt:
  speeds:
  - 0.25
  - 0.5
  - 0.75
  - 1.0
  - 1.25
  - 1.5
  - 1.75
  - 2.0
  - 2.25
  - 2.5
  - 2.75
  - 3.0
  gaits:
  - bound
  - trot
  sequences:
    bound:
      gait:
        duty_factor: 0.22
        phase_shift: 0.5
        stride_duration: 0.3
        pattern: bound
        lead: 0.0
      stride_guess: 0.25
    bound_no_flight:
      gait:
        duty_factor: 0.6
        phase_shift: 0.5
        stride_duration: 0.3
        pattern: bound
        lead: 0.0
      stride_guess: 0.3
    pronk:
      gait:
        duty_factor: 0.4
        phase_shift: 0.5
        stride_duration: 0.3
        pattern: pronk
        lead: 0.0
      stride_guess: 0.25
    trot:
      gait:
        duty_factor: 0.4
        phase_shift: 0.5
        stride_duration: 0.3
        pattern: trot
        lead: 0.0
      stride_guess: 0.3
    pace:
      gait:
        duty_factor: 0.4
        phase_shift: 0.5
        stride_duration: 0.3
        pattern: pace
        lead: 0.0
      stride_guess: 0.3
    trot_no_flight:
      gait:
        duty_factor: 0.6
        phase_shift: 0.5
        stride_duration: 0.3
        pattern: trot
        lead: 0.0
      stride_guess: 0.3
    pace_no_flight:
      gait:
        duty_factor: 0.6
        phase_shift: 0.5
        stride_duration: 0.3
        pattern: pace
        lead: 0.0
      stride_guess: 0.3
    gallop:
      gait:
        duty_factor: 0.3
        phase_shift: 0.5
        stride_duration: 0.3
        pattern: gallop
        lead: 0.1
      stride_guess: 0.3
    walk:
      gait:
        duty_factor: 0.6
        phase_shift: 0.5
        stride_duration: 0.4
        pattern: walk
        lead: 0.25
      stride_guess: 0.5
  measures:
  - cot
  friction: 0.6
  nodes: 10
  smoothing: 0.1
  friction_smoothing: 0.1
  clearance: 0.03
  swing_profile: true
  phase_min: 0.01
  phase_max: 0.6
  flight_min: 0.025
  max_step: 0.016
  pitch_limit: 0.6
  trunk_margin: 0.02
  body_clearance: 0.005
  cold_guesses:
  - 1.0
  - 1.6
  cold_every_speed: true
  max_iter: 3000
  tol: 1.0e-06
  check_position: 0.002
  check_angle: 0.05
  check_foot: 0.002
  check_force: 0.1
  smoothing_gaits: []
  smoothing_speeds:
  - 1.5
  smoothing_factor: 10.0
  anchor:
    gaits: []
    speeds:
    - 0.5
    - 1.5
    - 2.5
    pitch: 0.0873
    phase_min: 0.05
    clearance: 0.03
    clearance_share: 0.5
    stance_calf:
    - -1.9199
    - -1.2217
    landing_horizontal: 0.1
    landing_vertical:
    - -2.0
    - -0.01
    trunk_min: 0.08
  check_terms: 0.001
  workers: 2
  tracking:
    gaits: []
    speeds:
    - 0.5
    - 1.5
    - 2.5
    measure: cot
    kp_joint: 60.0
    kd_joint: 2.0
    kp_position:
    - 50.0
    - 400.0
    - 3000.0
    kd_position:
    - 150.0
    - 100.0
    - 300.0
    kp_attitude:
    - 1000.0
    - 1200.0
    - 100.0
    kd_attitude:
    - 40.0
    - 40.0
    - 8.0
    regularisation: 0.001
    foot_placement:
    - - 0.5
      - 0.35
    - - 1.5
      - 0.25
    - - 2.5
      - 0.125
    foot_placement_sideways: 0.3
    lateral_placement: 0.5
    torque_margin: 0.5
    settle_strides: 10
    record_strides: 30
run:
  out_dir: data/sim/runs
  save_log: true
  record: false
  rerun: false
