# The paper's plain forward sequence, for comparison only (docs/gaits.md):
# Leg1 -> Leg3 -> Leg4 -> Leg2, then one push of the whole stride, the full
# front/rear 3/4 of each reach segment, no body sway. On the shipped robot it
# fails `spider-gait check`: the robot tips when Leg1 lifts.
name: paper-plain-forward
description: The paper's forward sequence without sway (fails its check on purpose).
direction: forward
swing_order: [1, 3, 4, 2]
reach_fraction: 0.75
reach_clearance_mm: 0
stance_height_mm: -110
lift_height_mm: 40
neutral: robot
frames: {swing: 20, push: 8, sway: 8}
push: single
sway: false
cycle_time_ms: 10000
min_stability_margin_mm: 15
max_joint_step_deg: 15
