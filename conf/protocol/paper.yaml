# Run protocol (paper section IV; controller/protocol.py): stand, ramp to speed at ramp_gait, hold,
# change to the gait under test over transition_strides, settle, record.  Failure criteria of a run.
stand_time: 0.5
start_phase: 0.61
start_speed: 0.1
ramp_acceleration: 0.5
hold_time: 2.0
transition_strides: 5
settle_strides: 10
record_strides: 30
ramp_gait: {duty_factor: 0.22, phase_shift: 0.5, stride_duration: 0.22}
failure: {max_tilt_deg: 60.0, min_height: 0.15, speed_window: 1.0, speed_tolerance: 0.3, speed_tolerance_abs: 0.2,
  max_qp_failures: 10, body_contact: true}
