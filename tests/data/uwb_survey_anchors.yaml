# UWB anchors of the uwb_survey rostest (tests/integration/uwb_survey.test), sample building
# src/birs_planner/data/sample_floor.ifc. The robot surveys M104 LABORATOIRE (x 34-46, y 7-16) only:
#   L1 is inside M104, line of sight from the whole survey path;
#   W1 is in the neighbouring M105 ATELIER (x 46-56), 1 m behind the wall x = 46 and higher up:
#      every range to it crosses that wall (NLOS bias on some of them), and it lies outside the
#      surveyed area, so it is located from one side only.
anchors:
  - {id: L1, name: "Fume hood M104", x: 37.0, y: 13.5, z: 1.2}
  - {id: W1, name: "Electrical panel M105", x: 47.0, y: 12.5, z: 1.8}
