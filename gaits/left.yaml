# Walking left: the forward gait turned a quarter turn (Leg2 -> Leg4 -> Leg1 -> Leg3).
# Format and every field: docs/gait-format.md; the rules: docs/gaits.md.
# Tuned by `spider-gait tune --physics 12` (candidate #942; docs/gaits.md#reproduce):
# 16.4 mm/s (cycle 4.94 s, stride 81.1 mm), every check passed, and it walks in `spider-run physics`.
name: left
description: Left crawl, the forward order turned 90 degrees left.
direction: left
# Legs swing one at a time in this order (1 FR, 2 FL, 3 BL, 4 BR).
swing_order: [2, 4, 1, 3]
# Each leg strides in the outer 3/4 of its reachable segment along the
# travel direction (the paper's front 3/4 / rear 3/4 rule) ...
reach_fraction: 0.75
# ... after keeping 45 mm from both ends of the segment: room for the body
# sway and no servo parked at full stretch or at a joint limit.
reach_clearance_mm: 45
# The body stands 150 mm above the feet, its feet 110.5 mm out from the hips:
# the legs stand more upright than at the paper's -110 mm, so no servo holds
# more than 80 % of its stall torque (the robot file's max_load_fraction).
stance_height_mm: -150
neutral: {reach_mm: 110.5}
# The feet lift 24 mm; with the servos sagging under load at least 10 mm
# must remain (the sag check, docs/gaits.md#sag) ...
lift_height_mm: 24
min_swing_clearance_mm: 10
# ... and the commands are sag-compensated, so the servos settle where
# planned (the table's angles are commands; docs/gait-format.md).
sag_compensation: true
# The paper pushes once after all four swings; on this robot that sequence
# tips when the first front leg lifts (see docs/gaits.md), so the push is
# shared out between the swings and the body sways before each lift.
push: shared
sway: true
# Servo timing: 20 ms frames (a servo's refresh period), each stretch given
# the fewest frames (at least these) that keep every joint within 45 % of
# its speed, step and acceleration limits (docs/gaits.md#servo-timing).
frames: {swing: 3, push: 1, sway: 1}
timing: {frame_period_ms: 20, limit_fraction: 0.45}
min_stability_margin_mm: 15
max_joint_step_deg: 15
