# UWB anchors (equipment tags) in the sample building (src/birs_planner/data/sample_floor.ifc).
# One entry per anchor: id (unique), name (optional, defaults to id), x, y (m, map frame),
# z (m above the floor of its storey), storey (optional: the storey's name or GlobalId; absent =
# the storey the simulator starts on; only the anchors of the robot's storey are ranged).
# Seen from the default spawn pose (2, 15) in corridor W:
#   A1 is in the same corridor (line of sight, ~10 m);
#   A2 is on the west wall of M101 SALLE DE REUNION, behind the concrete block wall x=4
#      (non line of sight: its ranges may carry the NLOS bias).
anchors:
  - {id: A1, name: "Fire extinguisher W", x: 2.0, y: 25.0, z: 1.5}
  - {id: A2, name: "Electrical panel M101", x: 4.2, y: 10.0, z: 1.2}
