# A treadmill: the belt moves at belt_speed (m/s) under the robot; commanded to the belt speed, the robot
# stays in place.  COT distance = belt travel + the body's own displacement (the controller and the log's
# x are in the belt's frame; belt_x in the log is the belt's displacement).
name: treadmill
belt_speed: 0.5
