"""jackal_sim2d core library (pure Python, no rospy): the BIRS digital twin of a Jackal.

config      parameters (frozen dataclasses, one field per ROS parameter) and YAML loaders
world       static pybullet bodies from the building model and extra obstacles
robot       kinematic diff-drive base with velocity/acceleration limits and collision stops
odometry    wheel odometry with drift
lidar       2-D planar scanner that sees through glass
uwb         UWB ranging with Gaussian noise and NLOS bias
simulation  Simulation: all of the above stepped together, deterministic given a seed
lift        the simulated lift: a robot at a lift's spot rides it to another storey
"""
