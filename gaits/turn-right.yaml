# Turn in place to the right (clockwise seen from above), about the body
# centre, in the mirror image of the paper's swing order. Format and every
# field: docs/gait-format.md; the rules, and how the paper's 3/4 rule becomes
# a rule on reach arcs: docs/gaits.md#turning. The same stance, lift, timing
# and sag compensation as the tuned straight gaits, so that transitions join
# them.
name: turn-right
description: Turn in place to the right in the mirror image of the paper's swing order.
# No travel direction: the body turns about its centre (turn.centre_mm
# gives another centre; with a direction and turn.radius_mm the gait walks
# a curve instead). The arcs would allow 37.1 deg per cycle; the turn is
# capped at 30 deg so that three cycles make a right angle: the controller
# turns in whole cycles, and the world's corridors meet at right angles.
turn: {towards: right, max_deg_per_cycle: 30}
# Legs swing one at a time in this order (1 FR, 2 FL, 3 BL, 4 BR): the
# mirror image of turn-left's (the paper's) order, so that turning right is
# turning left seen in a mirror. In the paper's order the right turn rocks
# 5.5 deg and drags two feet in `spider-run physics` (docs/gaits.md#turning).
swing_order: [2, 4, 3, 1]
# Each foot moves on an arc about the turning centre. Every leg stands level
# with the body centre in the direction of the turn, so no end of its reach
# arc is the outer one: it strides in the middle 3/4 of the arc ...
reach_fraction: 0.75
# ... after keeping 30 mm from both ends of the arc: room for the body
# sway and no servo parked at full stretch or at a joint limit.
reach_clearance_mm: 30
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
