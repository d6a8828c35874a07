# An L-shaped corridor 1 m wide: 1.5 m east, then it turns left and runs
# 2 m north to the goal. The end of the first leg is a wall straight ahead,
# so a robot that only strafes (robots/controller-fixed.yaml) side-steps
# along it without ever seeing the way clear and stops; the steering policy
# (robots/controller.yaml) turns left into the second leg and walks on.
# Format: docs/controller.md. Units: millimetres, seconds.
name: corner
description: L-shaped corridor that turns left; the goal is round the corner.
start: {x_mm: 0, y_mm: 0, heading_deg: 0}
goal: {min_mm: [500, 2000], max_mm: [1500, 2400]}
time_limit_s: 900
temperature_c: 23.5
obstacles:
  - {name: back wall, min_mm: [-700, -600], max_mm: [-600, 600]}
  - {name: south wall, min_mm: [-600, -600], max_mm: [1600, -500]}
  - {name: inner wall, min_mm: [-600, 500], max_mm: [500, 600]}
  - {name: inner corner wall, min_mm: [400, 600], max_mm: [500, 2600]}
  - {name: east wall, min_mm: [1500, -500], max_mm: [1600, 2600]}
  - {name: north wall, min_mm: [500, 2500], max_mm: [1500, 2600]}
