# spider-kit controller policy: obstacle avoidance in a fixed order, left,
# then right, then back (spider-kit's first policy; the paper's Figs. 3 and 4
# switch gait at an obstacle but give no order). It strafes only: the body
# keeps its heading. Format and semantics: docs/controller.md. Use it with
# `spider-run replay --controller robots/controller-fixed.yaml` or `sim`;
# decisions are taken only at the end of a gait cycle, when all four feet
# are down. The default policy, robots/controller.yaml, steers instead.

obstacle:
  # The GH-311 reading at which the path counts as blocked (the paper: an
  # obstacle 30 cm away or closer).
  threshold_cm: 30
  # The path counts as clear above this distance (or with no echo). Equal to
  # the threshold: no hysteresis.
  clear_cm: 30

# Tried in order while the path stays blocked; each step walks at most
# `cycles` gait cycles (one cycle = one stride: 81.1 mm left and backward,
# 103.6 mm right and forward with the shipped gaits). With until_clear the
# step ends once the path is clear (plus after_clear_cycles); without it,
# it always walks its cycles.
# Left first (405 mm), then right (829 mm: back past the start and about as
# far again on the other side), then back away (243 mm).
avoid:
  - {gait: left, cycles: 5, until_clear: true}
  - {gait: right, cycles: 8, until_clear: true}
  - {gait: backward, cycles: 3, until_clear: false}

# Cycles an avoidance gait keeps walking after the sensor sees the path
# clear, so that the body and the legs, not just the sensor, pass the
# obstacle's edge.
after_clear_cycles: 2

# Forward cycles without an obstacle after which the next obstacle starts
# again at the first avoidance step. Meeting an obstacle again sooner goes on
# with the next step; when none is left the robot stops.
episode_cycles: 3

monitor:
  # The LabVIEW front panel's thermometer: a temperature record every 0.5 s.
  temperature_period_ms: 500
