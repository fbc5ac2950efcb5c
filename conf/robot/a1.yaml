# The Unitree A1 as the paper's Gazebo runs spawned it (robot/a1.urdf; 12.777 kg).
name: a1_xacro_gazebo
