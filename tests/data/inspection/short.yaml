# inspection-short: a 4-minute drive for the plausibility checks (tests/inspection,
# tests/apps/plausibility_corpus_test.cpp): paper-sim's sensors, mount, lever arms and jolts
# (so that the beam order shows), a 60 s static alignment, two starts and a stop (speed changes
# for the axis and time-offset checks), two 90 deg turns, and a 4 % hill (so that the DGPS
# heights' scale shows against the IMU's pitch).
name: inspection-short
description: "Tests: 60 s static, 15 m/s, a 4 % hill, right and left 90 deg, a stop and a restart"
start: {lat_deg: 28.2, lon_deg: 113.0, height_m: 50.0, yaw_deg: 0.0, speed_mps: 0}
profile:
  - {type: stop, duration_s: 60}
  - {type: speed, to_mps: 15, accel_mps2: 1.5, ramp_s: 2}
  - {type: cruise, duration_s: 30}
  - {type: turn, angle_deg: -90, rate_dps: 6, ramp_s: 3}
  - {type: cruise, duration_s: 20}
  - {type: speed, to_mps: 0, accel_mps2: 1.5, ramp_s: 2}
  - {type: stop, duration_s: 10}
  - {type: speed, to_mps: 15, accel_mps2: 1.5, ramp_s: 2}
  - {type: turn, angle_deg: 90, rate_dps: 6, ramp_s: 3}
  - {type: cruise, duration_s: 40}
road:
  start_grade_percent: 0
  grade:
    - {at_m: 300, grade_percent: 4, length_m: 100}
    - {at_m: 600, grade_percent: -4, length_m: 150}
    - {at_m: 1000, grade_percent: 0, length_m: 100}
vehicle: {pitch_gradient_deg_per_g: 1.5, roll_gradient_deg_per_g: 4.0}
jolts: {pitch_rms_deg: 0.2, roll_rms_deg: 0.1, heave_rms_m: 0.01, band_hz: [1.0, 1.5], components: 5, full_speed_mps: 5, seed: 2019}
misalignment: {heading_deg: 1.0, pitch_deg: 0.5, roll_deg: 0.3}
ldv: {tilt_error_beam1_deg: 1.0, tilt_error_beam2_deg: 1.0, lever_arm_b_m: [0, 0.8, -0.3]}
gnss: {lever_arm_b_m: [0, 0.5, 1.2]}
