# A more realistic A1 actuator (pipeline/sim/plant.py ActuatorSettings); the treadmill study's.  Sources:
coulomb_friction: 0.2   # N m: the checked-in A1 URDF's joint friction (a1_model.md)
viscous_damping: 0.01   # N m s/rad: the same URDF's joint damping
rotor_inertia: 0.01     # kg m^2 reflected at the joint: an assumption (no published A1 rotor data;
                        # the order of a 9:1 geared motor's rotor), as MuJoCo armature
knee_speed: 10.0        # rad/s: assumption, full torque up to here ...
max_speed: 21.0         # rad/s: ... falling to 0 at the A1's 21 rad/s joint speed limit
torque_noise: 0.2       # N m: assumption, noise of the current-based torque estimate (tauEst)
