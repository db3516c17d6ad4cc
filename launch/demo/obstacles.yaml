# The demo's site change: a pallet that is NOT in the BIM, left in the north corridor (N, y 26..30),
# on the outbound route. It covers y 26.4..27.4 and leaves 2.5 m free north of it.
obstacles:
  - {name: pallet_north_corridor, x: 20.0, y: 26.9, yaw: 0.0, size_x: 1.2, size_y: 1.0, height: 1.2, material: other}
