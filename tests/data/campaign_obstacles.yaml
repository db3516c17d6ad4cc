# The scan-campaign rostest's site change (tests/integration/campaign.test): a crate NOT in the
# BIM stands in the doorway of the ATELIER (door D14 at x 51, y 7.0; the room's only door), so the
# room cannot be reached although the BIM says it can: the campaign must skip it, "closed off".
obstacles:
  - {name: crate_in_atelier_door, x: 51.0, y: 7.0, yaw: 0.0, size_x: 2.0, size_y: 0.8, height: 1.2, material: other}
