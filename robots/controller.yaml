# spider-kit controller policy (the default): at the paper's 30 cm rule it
# steers from where the obstacle is. The two ultrasonic sensors of
# robots/spider.yaml look 12 deg to either side; the side whose sensor reads
# farther (no echo: farthest) is the freer side, and the robot turns in place
# toward it until both sensors read clear, then walks forward in its new
# heading. When both sides are closer than back_off.below_cm it backs off
# first. Format and semantics: docs/controller.md; the fixed order left ->
# right -> back is robots/controller-fixed.yaml. Decisions are taken only at
# the end of a gait cycle, when all four feet are down, and every gait change
# plays a transition table.

obstacle:
  # A reading at this distance or closer (any sensor) blocks the path.
  threshold_cm: 30
  # The path is clear when every sensor reads farther than this (or no
  # echo). Equal to the threshold: no hysteresis.
  clear_cm: 30

steer:
  # turn: turn-left / turn-right in place (30 deg per cycle with the
  # shipped gaits); strafe: left / right sideways.
  response: turn
  # On a tie (a wall square ahead, or a robot whose one sensor looks
  # straight ahead) the robot turns toward its course when it is off it,
  # else to this side.
  prefer: left
  # Most cycles of one turn while the path stays blocked (6 cycles: 180 deg);
  # then a new response is chosen from the readings.
  cycles: 6
  # Cycles the turn goes on after both sensors read clear: none (every
  # extra cycle is 30 deg more to turn back).
  after_clear_cycles: 0
  # Both sides at 25 cm or closer: too close to turn in place (the legs
  # sweep about the body centre); walk backward 2 cycles (162 mm), then
  # choose again.
  back_off: {below_cm: 25, gait: backward, cycles: 2}
  # Responses in one episode before the robot gives up and stops.
  max_responses: 8
  # Back to the course (the heading it started with) once past: after 4
  # forward cycles with the path clear, turn toward the course one cycle at a
  # time while the sensors on that side read farther than 100 cm.
  heading_return: {after_cycles: 4, clear_cm: 100}

# Cycles a fixed-order step walks after the path cleared (unused by steer,
# which has its own); kept for the shape of the file.
after_clear_cycles: 2

# Forward cycles without an obstacle after which the next obstacle opens a
# new episode (its responses counted from zero again).
episode_cycles: 3

monitor:
  # The LabVIEW front panel's thermometer: a temperature record every 0.5 s.
  temperature_period_ms: 500
