# Ideal torque sources within the A1's 33.5 N m (the paper's Gazebo model: joint damping and friction 0):
# the defaults of pipeline/sim/plant.py ActuatorSettings.
