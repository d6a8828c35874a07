# An open corridor 2.2 m wide with one box in the robot's lane: the robot
# walks forward, meets the box, side-steps left past it and walks on to the
# far end. Format: docs/controller.md. Units: millimetres, seconds.
name: corridor
description: Open corridor with one box to walk around.
start: {x_mm: 0, y_mm: 0, heading_deg: 0}
goal: {min_mm: [3000, -1100], max_mm: [3400, 1100]}
time_limit_s: 900
temperature_c: 23.5
obstacles:
  - {name: left wall, min_mm: [-600, 1100], max_mm: [3600, 1200]}
  - {name: right wall, min_mm: [-600, -1200], max_mm: [3600, -1100]}
  - {name: box, min_mm: [1300, -450], max_mm: [1600, 150]}
