# Two Jackals in corridor W of the sample building, facing each other 4 m apart
# (jackal_sim2d.config.load_robots: name, x, y in the map frame, yaw in rad).
robots:
  - {name: jackal1, x: 2.0, y: 10.0, yaw: 1.5708}
  - {name: jackal2, x: 2.0, y: 14.0, yaw: -1.5708}
