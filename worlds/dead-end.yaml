# A dead end: a bay 1.7 m wide closed ahead. Side-stepping left and right
# does not clear the path, so the policy backs away with the backward gait,
# meets the end wall again and stops (no gait can move on). There is no
# goal: the run ends when the controller stops or at the time limit.
# Format: docs/controller.md. Units: millimetres, seconds.
name: dead-end
description: Bay closed ahead; left and right do not clear it.
start: {x_mm: 0, y_mm: 0, heading_deg: 0}
time_limit_s: 600
temperature_c: 23.5
obstacles:
  - {name: left wall, min_mm: [-800, 850], max_mm: [1400, 950]}
  - {name: right wall, min_mm: [-800, -950], max_mm: [1400, -850]}
  - {name: end wall, min_mm: [1000, -850], max_mm: [1100, 850]}
