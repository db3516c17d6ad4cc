# The demo's UWB-tagged equipment in the open area CORRIDOR EST (E, x 56..64, y 0..30).
# x, y are the simulated truth; the locator reads only ids, names and heights (z).
anchors:
  - {id: id34, name: "Generator", x: 59.0, y: 6.5, z: 1.2}
  - {id: id36, name: "Welding station", x: 61.5, y: 22.0, z: 1.6}
