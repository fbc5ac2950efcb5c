# Ideal torque sources within the A1's 33.5 N m (the paper's Gazebo model: joint damping and friction 0).
coulomb_friction: 0.0
viscous_damping: 0.0
rotor_inertia: 0.0
knee_speed: null
max_speed: 21.0
torque_noise: 0.0
seed: 0
