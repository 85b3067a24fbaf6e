# tiny: a 3.5-minute drive for the `ldvcal montecarlo` smoke test (tests/evaluation). The
# paper's sensors (defaults) and mount (1 deg heading, 0.5 deg pitch, 0.3 deg roll, 1 deg tilt),
# a 60 s static alignment, 15 m/s, a right and a left 90 deg turn with 30 s straights.
name: tiny
description: "Tests: 60 s static, 15 m/s, right 90 deg, left 90 deg, 30 s straights"
start: {lat_deg: 28.2, lon_deg: 113.0, height_m: 50.0, yaw_deg: 0.0, speed_mps: 0}
profile:
  - {type: stop, duration_s: 60}
  - {type: speed, to_mps: 15, accel_mps2: 1.0, ramp_s: 2}
  - {type: cruise, duration_s: 30}
  - {type: turn, angle_deg: -90, rate_dps: 3, ramp_s: 3}
  - {type: cruise, duration_s: 30}
  - {type: turn, angle_deg: 90, rate_dps: 3, ramp_s: 3}
  - {type: cruise, duration_s: 30}
misalignment: {heading_deg: 1.0, pitch_deg: 0.5, roll_deg: 0.3}
ldv: {tilt_error_beam1_deg: 1.0, tilt_error_beam2_deg: 1.0, lever_arm_b_m: [0, 0.8, -0.3]}
