# A treadmill: the belt moves at belt_speed (m/s) under the robot; commanded to the belt speed, the robot
# stays in place.  COT distance = belt travel + the body's own displacement (the controller and the log's
# x are in the belt's frame; belt_x in the log is the belt's displacement).
name: treadmill
belt_speed: 0.5
contact:
  foot_friction: 0.6
  body_friction: 0.2
  foot_solref: [-200000.0, -1000.0]
  foot_solimp: [0.95, 0.99, 0.001]
  cone: elliptic
  impratio: 10.0
