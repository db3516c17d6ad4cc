# The fleet of launch/fleet.launch on the sample building: names (each robot's namespace and tf
# prefix) and spawn poses (map frame, metres, yaw in rad). The simulator spawns the first
# robots:=N of them and each robot's AMCL starts at its pose (birs_planner.planning.fleet.load_fleet).
# jackal1 and jackal2 start side by side in corridor W, 4.5 and 5.1 m from door D04 (1.2 m wide:
# one robot at a time), so that the two of them sent north through it meet there.
robots:
  - {name: jackal1, x: 1.2, y: 24.5, yaw: 1.5708}
  - {name: jackal2, x: 2.8, y: 23.0, yaw: 1.5708}
  - {name: jackal3, x: 60.0, y: 10.0, yaw: 1.5708}
  - {name: jackal4, x: 60.0, y: 20.0, yaw: -1.5708}
