# Hostile inputs: every class of bad input a user can give spider-kit, with
# the exit status and the words of the one-line error it must end in. Run by
# tests/cli/hostile.rs, which also checks for every case: no panic, one line
# on stderr for an error, no non-finite number in the output of a command
# that exits 0, and nothing half-written (no output file, no .spider-kit-*
# temporary) after a failure.
#
# Fields of a case:
#   name    what it shows
#   robot   edits [from, to] to robots/spider.yaml, written to {dir}/robot.yaml
#   gait    edits [from, to] to gaits/forward.yaml, written to {dir}/gait.yaml
#   files   more files in {dir}: name -> text
#   run     the command; {dir}, {robot} and {gait} are substituted
#   exit    the exit status
#   stderr  words the error must contain (for exit 0: stdout)
#   absent  files in {dir} that must not exist afterwards
#
# New classes of bad input get a case here.

# --- Robot file: numbers beyond physical bounds (docs/robot-format.md#bounds)
- name: a theta offset of 1e308 used to give an FK check of 250 mm and exit 0
  robot: [["- {a_mm: 80, alpha_deg: 0, d_mm: 0, theta_offset_deg: 0}", "- {a_mm: 80, alpha_deg: 0, d_mm: 0, theta_offset_deg: 1e308}"]]
  run: [spider-ik, --robot, "{robot}", solve, --leg, "1", "190", "0", "-110"]
  exit: 2
  stderr: ["robot.yaml:", "theta_offset_deg must lie within [-360, 360] deg, got 1e308"]
- name: a theta offset of 1e17 (an FK check of 10 mm) is refused too
  robot: [["theta_offset_deg: -90}", "theta_offset_deg: 1e17}"]]
  run: [spider-ik, --robot, "{robot}", check-robot]
  exit: 2
  stderr: ["tibia (joint 3) theta_offset_deg must lie within [-360, 360] deg, got 1e17"]
- name: a femur of 1e308 mm used to write length="inf" into the URDF
  robot: [["- {a_mm: 80,", "- {a_mm: 1e308,"]]
  run: [spider-ik, --robot, "{robot}", urdf, --output, "{dir}/spider.urdf"]
  exit: 2
  stderr: ["femur (joint 2) a_mm (link length L2) must lie within (0, 10000] mm, got 1e308"]
  absent: [spider.urdf]
- name: a femur of 1e308 mm used to crash workspace --plot inside plotters
  robot: [["- {a_mm: 80,", "- {a_mm: 1e308,"]]
  run: [spider-ik, --robot, "{robot}", workspace, --leg, "1", --plot, "{dir}/v1.png"]
  exit: 2
  stderr: ["a_mm (link length L2) must lie within (0, 10000] mm"]
  absent: [v1.png]
- name: a coxa d of 1e308 mm used to hang workspace and leave a temporary PNG
  robot: [["- {a_mm: 55, alpha_deg: 90, d_mm: 0,", "- {a_mm: 55, alpha_deg: 90, d_mm: 1e308,"]]
  run: [spider-ik, --robot, "{robot}", workspace, --leg, "1", --plot, "{dir}/v1.png"]
  exit: 2
  stderr: ["coxa (joint 1) d_mm must lie within [-10000, 10000] mm, got 1e308"]
  absent: [v1.png]
- name: a centre of mass at 1e308 mm used to print CoM (inf, ...)
  robot: [["com_mm: [8.0, 0.0, 35.0]", "com_mm: [1e308, 0.0, 35.0]"]]
  run: [spider-ik, --robot, "{robot}", check-robot]
  exit: 2
  stderr: ["body.com_mm[0] must lie within [-10000, 10000] mm, got 1e308"]
- name: the same centre of mass used to give margin -inf in spider-gait check
  robot: [["com_mm: [8.0, 0.0, 35.0]", "com_mm: [1e308, 0.0, 35.0]"]]
  run: [spider-gait, --robot, "{robot}", check, forward]
  exit: 2
  stderr: ["body.com_mm[0] must lie within"]
- name: a mass beyond 1000 kg
  robot: [["mass_kg: 2.2", "mass_kg: 1e308"]]
  run: [spider-ik, --robot, "{robot}", check-robot]
  exit: 2
  stderr: ["body.mass_kg must lie within (0, 1000] kg, got 1e308"]
- name: a body length beyond 10 m
  robot: [["length_mm: 260", "length_mm: 1e12"]]
  run: [spider-ik, --robot, "{robot}", check-robot]
  exit: 2
  stderr: ["body.length_mm must lie within (0, 10000] mm, got 1e12"]
- name: a mount 1e308 mm away
  robot: [["mount_symmetric: {x_mm: 110,", "mount_symmetric: {x_mm: 1e308,"]]
  run: [spider-ik, --robot, "{robot}", check-robot]
  exit: 2
  stderr: ["mount x_mm must lie within [-10000, 10000] mm, got 1e308"]
- name: a servo gain of 1e308 us per degree
  robot: [["servo:\n    - {centre_us: 1500, us_per_deg: 10,", "servo:\n    - {centre_us: 1500, us_per_deg: 1e308,"]]
  run: [spider-ik, --robot, "{robot}", check-robot]
  exit: 2
  stderr: ["coxa servo us_per_deg must lie within [0.01, 1000] us/deg, got 1e308"]
- name: a servo gain of 1e-320 us per degree (angles from pulses divide by it)
  robot: [["servo:\n    - {centre_us: 1500, us_per_deg: 10,", "servo:\n    - {centre_us: 1500, us_per_deg: 1e-320,"]]
  run: [spider-ik, --robot, "{robot}", check-robot]
  exit: 2
  stderr: ["us_per_deg must lie within [0.01, 1000] us/deg, got 1e-320"]
- name: a joint speed limit of 1e308 deg/s
  robot: [["max_speed_deg_s: [300, 300, 300]", "max_speed_deg_s: [300, 1e308, 300]"]]
  run: [spider-ik, --robot, "{robot}", check-robot]
  exit: 2
  stderr: ["max_speed_deg_s must be three numbers within (0, 36000] deg/s"]
- name: a neutral reach of 1e308 mm
  robot: [["neutral_reach_mm: 130", "neutral_reach_mm: 1e308"]]
  run: [spider-ik, --robot, "{robot}", check-robot]
  exit: 2
  stderr: ["neutral_reach_mm must lie within (0, 10000] mm, got 1e308"]
- name: a sensor range of 1e308 cm
  robot: [["yaw_deg: -12\n      beam_width_deg: 30\n      range_cm: [2, 400]", "yaw_deg: -12\n      beam_width_deg: 30\n      range_cm: [2, 1e308]"]]
  run: [spider-ik, --robot, "{robot}", check-robot]
  exit: 2
  stderr: ["sensors.ultrasonics[1].range_cm must be [min, max] with 0 <= min < max <= 100000"]
- name: two sensors with one name
  robot: [["- name: right", "- name: left"]]
  run: [spider-ik, --robot, "{robot}", check-robot]
  exit: 2
  stderr: ["robot.yaml:", "sensors.ultrasonics[1].name 'left' is used twice"]
- name: a listed sensor without a name
  robot: [["- name: right\n      position_mm", "- position_mm"]]
  run: [spider-ik, --robot, "{robot}", check-robot]
  exit: 2
  stderr: ["robot.yaml:", "sensors.ultrasonics[1] needs a name"]
- name: both sensor forms at once
  robot: [["sensors:\n", "sensors:\n  ultrasonic: {position_mm: [130, 0, 20], beam_width_deg: 30, range_cm: [2, 400]}\n"]]
  run: [spider-ik, --robot, "{robot}", check-robot]
  exit: 2
  stderr: ["robot.yaml:", "give either ultrasonic (one sensor) or ultrasonics (a list), not both"]

# --- Robot file: YAML that is "strict" in name only
- name: a YAML 1.1 boolean (yes) is not a boolean
  gait: [["sway: true", "sway: yes"]]
  run: [spider-gait, check, "{gait}"]
  exit: 2
  stderr: ["gait.yaml:", "not a boolean: write true or false"]
- name: a tag on a number is refused
  robot: [["mass_kg: 2.2", "mass_kg: !custom 2.2"]]
  run: [spider-ik, --robot, "{robot}", check-robot]
  exit: 2
  stderr: ["robot.yaml:", "unsupported tag `!custom`: these files use no YAML tags"]
- name: a null name speaks the project's words, not the backend's
  robot: [["name: spider-sbrio", "name: ~"]]
  run: [spider-ik, --robot, "{robot}", check-robot]
  exit: 2
  stderr: ["robot.yaml:", "a text value is required here, not null"]
- name: two YAML documents in one file
  robot: [["{channel: 11, direction: -1}]", "{channel: 11, direction: -1}]\n---\nname: second"]]
  run: [spider-ik, --robot, "{robot}", check-robot]
  exit: 2
  stderr: ["robot.yaml:", "the file holds more than one YAML document"]

# --- Gait file: bounds on sizes and times (docs/gait-format.md#bounds)
- name: ten million frames per swing used to abort allocating 31 GB
  gait: [["frames: {swing: 3, push: 1, sway: 1}", "frames: {swing: 10000000, push: 8, sway: 8}"]]
  run: [spider-gait, check, "{gait}"]
  exit: 2
  stderr: ["frames.swing must be at most 1000 (a cycle of at most 12000 frames), got 10000000"]
- name: a million frames per push
  gait: [["frames: {swing: 3, push: 1, sway: 1}", "frames: {swing: 20, push: 1000000, sway: 8}"]]
  run: [spider-gait, generate, "{gait}"]
  exit: 2
  stderr: ["frames.push must be at most 1000"]
- name: a cycle of 1e12 ms used to export a frame period clamped to 4294967295 us
  gait: [["timing: {frame_period_ms: 20, limit_fraction: 0.45}", "cycle_time_ms: 1e12"]]
  run: [spider-gait, export, --gaits, "{gait}", --no-plots, --no-transitions, --out, "{dir}/out"]
  exit: 2
  stderr: ["cycle_time_ms must lie within [1, 3600000] ms, got 1e12"]
  absent: [out]
- name: a cycle of 1e-320 ms (a denormal) used to give joint speeds of inf deg/s
  gait: [["timing: {frame_period_ms: 20, limit_fraction: 0.45}", "cycle_time_ms: 1e-320"]]
  run: [spider-gait, check, "{gait}"]
  exit: 2
  stderr: ["cycle_time_ms must lie within [1, 3600000] ms, got 1e-320"]
- name: a lift of 1e308 mm
  gait: [["lift_height_mm: 24", "lift_height_mm: 1e308"]]
  run: [spider-gait, check, "{gait}"]
  exit: 2
  stderr: ["lift_height_mm must lie within (0, 10000] mm, got 1e308"]
- name: a stance height of -1e308 mm
  gait: [["stance_height_mm: -150", "stance_height_mm: -1e308"]]
  run: [spider-gait, check, "{gait}"]
  exit: 2
  stderr: ["stance_height_mm must lie within [-10000, 10000] mm"]
- name: a clearance of 1e308 mm
  gait: [["reach_clearance_mm: 30", "reach_clearance_mm: 1e308"]]
  run: [spider-gait, check, "{gait}"]
  exit: 2
  stderr: ["reach_clearance_mm must lie within [0, 10000] mm"]
- name: a required margin of 1e308 mm
  gait: [["min_stability_margin_mm: 15", "min_stability_margin_mm: 1e308"]]
  run: [spider-gait, check, "{gait}"]
  exit: 2
  stderr: ["min_stability_margin_mm must lie within [0, 10000] mm"]
- name: a joint step of 1e308 degrees
  gait: [["max_joint_step_deg: 15", "max_joint_step_deg: 1e308"]]
  run: [spider-gait, check, "{gait}"]
  exit: 2
  stderr: ["max_joint_step_deg must lie within (0, 360] deg"]
- name: --frames-per-swing beyond the bound
  run: [spider-gait, export, --frames-per-swing, "100000", --out, "{dir}/out"]
  exit: 2
  stderr: ["100000 is not in 3..=1000"]
  absent: [out]

# --- Targets and angles on the command line and in batches
- name: "a target of 1e308 mm is out of range, not too far at inf mm"
  run: [spider-ik, solve, --leg, "1", "1e308", "0", "-110"]
  exit: 2
  stderr: ["target x = 1e308 mm is out of range (at most 1000000 mm"]
- name: a target beyond f64's hypot (1.7e308) too
  run: [spider-ik, solve, --leg, "2", "--frame", "body", "1.7e308", "1.7e308", "0"]
  exit: 2
  stderr: ["is out of range"]
- name: a batch row beyond range is marked out_of_range
  files: {in.csv: "leg,x,y,z\n1,190,0,-110\n1,1e300,0,0\n"}
  run: [spider-ik, solve, --input, "{dir}/in.csv", --output, "{dir}/o.csv"]
  exit: 1
  stderr: ["in.csv:3:", "is out of range", "(out_of_range)", "1 of 2 rows failed"]
- name: --height beyond range
  run: [spider-ik, reach, --leg, "1", --direction, forward, --height, "1e308"]
  exit: 2
  stderr: ["--height 1e308 mm is out of range"]
- name: --strict on a single target is refused, not ignored
  run: [spider-ik, solve, --leg, "1", --strict, "190", "0", "-110"]
  exit: 2
  stderr: ["--strict is for a batch"]

# --- Calibration that cannot be trusted
- name: a measured x of 1e308 used to give RMS inf and still --write
  files:
    m.csv: "leg,q1,q2,q3,x,y,z\n1,0,0,0,1e308,0,0\n1,10,10,10,200,0,-50\n1,-10,20,-30,190,-30,-20\n"
  run: [spider-ik, calibrate, --measurements, "{dir}/m.csv", --write, "{dir}/mine.yaml"]
  exit: 2
  stderr: ["m.csv:2: x 1e308 must lie within [-10000, 10000] mm"]
  absent: [mine.yaml]
- name: one pose measured twelve times with 1e-9 jitter is one pose, and nothing is written
  files:
    m.csv: "leg,q1,q2,q3,x,y,z\n1,0.000000001,20,-30,226.84,-160.4,-81.51\n1,-0.000000001,20,-30,226.84,-160.4,-81.51\n1,0.000000002,20,-30,226.84,-160.4,-81.51\n1,-0.000000002,20,-30,226.84,-160.4,-81.51\n1,0.000000003,20,-30,226.84,-160.4,-81.51\n1,-0.000000003,20,-30,226.84,-160.4,-81.51\n1,0.000000004,20,-30,226.84,-160.4,-81.51\n1,-0.000000004,20,-30,226.84,-160.4,-81.51\n1,0.000000005,20,-30,226.84,-160.4,-81.51\n1,-0.000000005,20,-30,226.84,-160.4,-81.51\n1,0.000000006,20,-30,226.84,-160.4,-81.51\n1,-0.000000006,20,-30,226.84,-160.4,-81.51\n"
  run: [spider-ik, calibrate, --measurements, "{dir}/m.csv", --write, "{dir}/mine.yaml"]
  exit: 1
  stderr: ["nothing written to", "mine.yaml"]
  absent: [mine.yaml]

# --- Traces, worlds
- name: a trace ending at 1e12 ms used to write 130 MB/s without end
  files: {t.csv: "time_ms,distance_cm,smoke,temperature_c\n0,100,0,20\n1e12,100,0,20\n"}
  run: [spider-run, replay, --sensors, "{dir}/t.csv", --out, "{dir}/replay"]
  exit: 2
  stderr: ["t.csv:3: time_ms must be between 0 and 86400000 (one day, the longest replay)"]
  absent: [replay]
- name: a world starting 1e308 mm away
  files:
    w.yaml: "name: far\nstart: {x_mm: 1e308, y_mm: 0}\ntime_limit_s: 10\n"
  run: [spider-run, sim, --world, "{dir}/w.yaml", --out, "{dir}/sim"]
  exit: 2
  stderr: ["w.yaml:", "start.x_mm must lie within [-10000000, 10000000] mm, got 1e308"]
  absent: [sim]

# --- Outputs that are not regular files, and paths that do not exist
- name: a batch into /dev/null writes through it and leaves it a device
  files: {in.csv: "leg,x,y,z\n1,190,0,-110\n"}
  run: [spider-ik, solve, --input, "{dir}/in.csv", --output, /dev/null]
  exit: 0
  stderr: []
- name: a single target's --output is written, not ignored
  run: [spider-ik, solve, --leg, "1", --format, csv, "190", "0", "-110", --output, "{dir}/one.csv"]
  exit: 0
  stderr: []
- name: an output folder that does not exist
  run: [spider-ik, urdf, --output, "{dir}/no/such/folder/x.urdf"]
  exit: 3
  stderr: ["cannot write output '", "no/such/folder/x.urdf'"]
- name: an output that is a folder
  files: {"sub/keep": ""}
  run: [spider-ik, urdf, --output, "{dir}/sub"]
  exit: 3
  stderr: ["sub", "it is a folder, not a file"]
- name: a missing robot file
  run: [spider-ik, --robot, "{dir}/none.yaml", check-robot]
  exit: 2
  stderr: ["cannot read robot file '", "none.yaml'"]
