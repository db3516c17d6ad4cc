# Two robots on Office A's Level 1 (../shared/data/ifc/Office_A_20110811.ifc, bench/fleet_office_a.py):
# jackal1 in corridor 121 at its centre, jackal2 in room 115 behind the 0.9 m door
# M_Single-Flush ...184835 (at 29.0, -14.4), which is the only way in or out of 115.
robots:
  - {name: jackal1, x: 24.37, y: -13.46, yaw: 0.0}
  - {name: jackal2, x: 28.7, y: -17.3, yaw: 1.5708}
