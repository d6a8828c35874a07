# The first shipped forward gait (docs/examples/forward-paper-stance.yaml)
# with its frames timed from the servo limits instead of a fixed cycle
# time: 20 ms per frame (a 50 Hz servo refresh) and, per stretch of the
# plan, the fewest frames at which every joint stays within 60 % of its
# speed and acceleration limits. Like that gait it fails the servo load
# check (L22 at its stall torque); the shipped gaits are servo-timed too.
# Format: docs/gait-format.md#timing; what it gives: docs/gaits.md#servo-timing.
name: forward-servo-timed
description: Forward crawl, timed from the servo limits.
direction: forward
swing_order: [1, 3, 4, 2]
reach_fraction: 0.75
reach_clearance_mm: 30
stance_height_mm: -110
lift_height_mm: 40
neutral: robot
push: shared
sway: true
timing: {frame_period_ms: 20, limit_fraction: 0.6}
min_stability_margin_mm: 15
max_joint_step_deg: 15
