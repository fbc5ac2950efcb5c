# Flat ground.  Contact settings: robot/model.py (ContactSettings) explains each.
name: flat
contact:
  foot_friction: 0.6
  body_friction: 0.2
  foot_solref: [-200000.0, -1000.0]
  foot_solimp: [0.95, 0.99, 0.001]
  cone: elliptic
  impratio: 10.0
