# The fleet test's site change: a pallet (not in the BIM) against the north wall of corridor N,
# which both robots drive along; the merged map must hold it as one change.
obstacles:
  - {name: pallet_fleet, x: 14.0, y: 29.2, yaw: 0.0, size_x: 1.0, size_y: 0.8, height: 1.2, material: other}
