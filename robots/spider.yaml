# spider-kit default robot: the four-legged, 3-DOF-per-leg aluminium spider of
# "Adaptive Intelligent Spider Robot" (Teymourzadeh et al.), rebuilt with
# common parts. Every number says where it comes from; replace them with
# measurements of your own robot. Format: docs/robot-format.md.
# Units: millimetres, degrees, kilograms, microseconds.

name: spider-sbrio
description: >-
  Aluminium servo-bracket quadruped carrying an NI sbRIO-class controller
  board, standard-size (MG996R-class) servos in aluminium U-brackets.

# The spider posture: knee above the line from femur joint to foot.
default_knee: up

body:
  # Aluminium chassis plate, sized to carry an sbRIO-class board (about
  # 200 x 150 mm on standoffs) with room for the hip servos at the corners.
  length_mm: 260
  width_mm: 200
  # Estimate: board and standoffs 0.45 kg, 12 servos x 55 g = 0.66 kg,
  # 12 aluminium brackets 0.30 kg, chassis plate 0.30 kg, 2S LiPo 0.13 kg,
  # Wi-Fi router module 0.25 kg, sensors and wiring 0.11 kg: 2.2 kg.
  mass_kg: 2.2
  # Slightly forward of the centre (ultrasonic sensor and router at the
  # front), 35 mm above the plate (board stack). Body frame, mm.
  com_mm: [8.0, 0.0, 35.0]

# The obstacle sensors (GH-311, HC-SR04-class ultrasonic rangers; the paper
# speaks of "both ultrasonic sensors"): two at the front edge of the chassis
# plate, angled 12 deg to either side so that their beams overlap by 6 deg
# straight ahead and together cover 54 deg. Comparing the two tells the
# controller which side is freer (docs/controller.md). Beam and range are
# the usual HC-SR04 datasheet figures (15 deg half angle, 2-400 cm). A robot
# with one sensor writes `ultrasonic:` with one mapping instead of the list
# (docs/robot-format.md).
sensors:
  ultrasonics:
    - name: left
      position_mm: [130, 40, 20]
      yaw_deg: 12
      beam_width_deg: 30
      range_cm: [2, 400]
    - name: right
      position_mm: [130, -40, 20]
      yaw_deg: -12
      beam_width_deg: 30
      range_cm: [2, 400]

# Every leg takes these values unless it gives its own.
template:
  # Hip servos at the chassis corners. Given for the front-left leg; the
  # others are mirrored: FR (+x, -y, -yaw), BL (-x, +y, 180 - yaw),
  # BR (-x, -y, yaw - 180).
  mount_symmetric: {x_mm: 110, y_mm: 80, z_mm: 0, yaw_deg: 45}
  # The paper's leg (eq. 2): a = L1, L2, L3; alpha = 90, 0, 0; d = 0.
  # L1 55 mm: hip servo axis to femur servo axis through a U + L bracket
  # pair. L2 80 mm: two U-brackets back to back. L3 125 mm: bracket plus
  # foot tube. The tibia offset of -90 deg puts the servo centre (q3 = 0)
  # at a tibia square to the femur, so the servo's +-90 deg covers the
  # knee-up branch.
  dh:
    - {a_mm: 55, alpha_deg: 90, d_mm: 0, theta_offset_deg: 0}
    - {a_mm: 80, alpha_deg: 0, d_mm: 0, theta_offset_deg: 0}
    - {a_mm: 125, alpha_deg: 0, d_mm: 0, theta_offset_deg: -90}
  # Servo travel +-90 deg, less bracket collisions: the coxa must not swing
  # into the neighbouring leg (legs are 90 deg apart), the U-brackets of
  # femur and tibia hit each other beyond +-80 deg.
  limits_deg:
    - [-60, 60]
    - [-80, 85]
    - [-80, 80]
  # MG996R: 0.17 s / 60 deg at 4.8 V = 353 deg/s; 300 deg/s leaves margin
  # for load.
  max_speed_deg_s: [300, 300, 300]
  # Foot 130 mm out from the coxa axis in the neutral stance.
  neutral_reach_mm: 130
  # Hobby-servo pulse: 1500 us at centre, 10 us per degree, accepted range
  # 600..2400 us (+-90 deg). Calibrate each servo and override here.
  servo:
    - {centre_us: 1500, us_per_deg: 10, direction: 1, min_us: 600, max_us: 2400}
    - {centre_us: 1500, us_per_deg: 10, direction: 1, min_us: 600, max_us: 2400}
    - {centre_us: 1500, us_per_deg: 10, direction: 1, min_us: 600, max_us: 2400}

# Legs as numbered in the paper's Figs. 7-10. Channel of joint j of leg i:
# 3 (i - 1) + (j - 1). Right-side femur and tibia servos are mounted
# mirrored, so their direction is reversed.
legs:
  - id: 1
    name: FR
    servo: [{channel: 0}, {channel: 1, direction: -1}, {channel: 2, direction: -1}]
  - id: 2
    name: FL
    servo: [{channel: 3}, {channel: 4}, {channel: 5}]
  - id: 3
    name: BL
    servo: [{channel: 6}, {channel: 7}, {channel: 8}]
  - id: 4
    name: BR
    servo: [{channel: 9}, {channel: 10, direction: -1}, {channel: 11, direction: -1}]
