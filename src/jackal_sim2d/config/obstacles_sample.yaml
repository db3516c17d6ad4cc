# Obstacles that are NOT in the building model, to exercise map merging (bim_map_merge).
# One upright box per entry: name, x, y (m, centre, map frame), size_x, size_y (m, along the
# box's own axes), yaw (rad, optional, 0), height (m, optional, 1.0; it stands on the floor),
# material (optional, "other"; one of concrete drywall glass door furniture other -- glass
# boxes block the robot but are invisible to the lidar), storey (optional: the storey's name or
# GlobalId it stands on; absent = the storey the simulator starts on; only the obstacles of the
# storey the world is of exist).
#
# A loaded pallet against the north wall of corridor S2 (y 4..7, inner faces 4.1 and 6.9):
# it covers y 6.0..6.6 and leaves 1.9 m free south of it for the robot to pass.
obstacles:
  - {name: pallet_s2, x: 43.0, y: 6.3, yaw: 0.0, size_x: 1.2, size_y: 0.6, height: 1.0, material: other}
