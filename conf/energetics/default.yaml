# pipeline/energetics.py.  motor_constant: K of the electrical proxy, N m/sqrt(W) at the joint, an
# assumption (no public A1 winding data).  belt_speed: treadmill belt, m/s (0 on ground).
motor_constant: 1.2
belt_speed: 0.0
