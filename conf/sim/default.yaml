# Physics: MuJoCo step (s, at most 0.0005); the controller runs at control_dt (s).
timestep: 0.0005
control_dt: 0.002
