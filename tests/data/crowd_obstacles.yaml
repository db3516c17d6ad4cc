# tests/integration/amcl_crowd.test: 10 people (0.35 m boxes, 1.7 m tall, not in the BIM) stand around the
# robot at (43, 5.5) in corridor S2 (y 4..7), their centres 0.7 m from it from bearing 60 to 300
# degrees, 0.35 m apart, leaving the way east free: from the robot they hide about 70 % of the
# lidar's directions. With the filter as it was (no clutter filter, a collapse taken at once)
# the estimate jumped 28 m away during the turns.
obstacles:
  - {name: person_060, x: 43.350, y: 6.106, size_x: 0.35, size_y: 0.35, yaw: 1.047, height: 1.7}
  - {name: person_087, x: 43.041, y: 6.199, size_x: 0.35, size_y: 0.35, yaw: 1.513, height: 1.7}
  - {name: person_113, x: 42.723, y: 6.143, size_x: 0.35, size_y: 0.35, yaw: 1.978, height: 1.7}
  - {name: person_140, x: 42.464, y: 5.950, size_x: 0.35, size_y: 0.35, yaw: 2.443, height: 1.7}
  - {name: person_167, x: 42.319, y: 5.661, size_x: 0.35, size_y: 0.35, yaw: 2.909, height: 1.7}
  - {name: person_193, x: 42.319, y: 5.339, size_x: 0.35, size_y: 0.35, yaw: 3.374, height: 1.7}
  - {name: person_220, x: 42.464, y: 5.050, size_x: 0.35, size_y: 0.35, yaw: 3.840, height: 1.7}
  - {name: person_247, x: 42.723, y: 4.857, size_x: 0.35, size_y: 0.35, yaw: 4.305, height: 1.7}
  - {name: person_273, x: 43.041, y: 4.801, size_x: 0.35, size_y: 0.35, yaw: 4.771, height: 1.7}
  - {name: person_300, x: 43.350, y: 4.894, size_x: 0.35, size_y: 0.35, yaw: 5.236, height: 1.7}
