# The forward gait spider-kit shipped until 2026-12-17 (gaits/forward.yaml
# then): the paper's swing order at a -110 mm stance, 40 mm lift and a
# uniform 10 s cycle (12.9 mm/s). It fails the servo load check: on three
# feet it holds the FL femur (L22) at its stall torque, over the robot
# file's 80 % allowance. Kept as the example the docs and tests compare
# with; the shipped gaits are its tuned successors (docs/gaits.md).
# Format and every field: docs/gait-format.md; the rules: docs/gaits.md.
name: forward-paper-stance
description: The first shipped forward crawl, at the paper's stance.
direction: forward
# Legs swing one at a time in this order (1 FR, 2 FL, 3 BL, 4 BR).
swing_order: [1, 3, 4, 2]
# Each leg strides in the outer 3/4 of its reachable segment along the
# travel direction (the paper's front 3/4 / rear 3/4 rule) ...
reach_fraction: 0.75
# ... after keeping 30 mm from both ends of the segment: room for the body
# sway, and no leg at full stretch.
reach_clearance_mm: 30
stance_height_mm: -110
lift_height_mm: 40
neutral: robot
frames: {swing: 20, push: 8, sway: 8}
# The paper pushes once after all four swings; on this robot that sequence
# tips when the first front leg lifts (see docs/gaits.md), so the push is
# shared out between the swings and the body sways before each lift.
push: shared
sway: true
cycle_time_ms: 10000
min_stability_margin_mm: 15
max_joint_step_deg: 15
