# Stress scenario for `ldvcal montecarlo` and benchmarks/ins/stop_detection_table (issue #14
# item 3): paper-sim (scenarios/paper-sim.yaml, Wang et al. 2019 section 3.1) with one thing
# changed, marked "STRESS" below; everything else is paper-sim's, with its reasons in
# docs/scenarios.md. Units are in the key names.
#
# Stops mid-drive: after the 780 s static alignment the car stops six times at traffic lights,
# for 30, 45, 20, 60, 25 and 40 s (220 s standing in all), braking at 1.5 m/s^2 and pulling away
# at 1 m/s^2 as paper-sim's first speed-up; the paper's two turns stay where paper-sim has them
# (after the second and third cruises). The stops are not declared in dataset.yaml (which names
# only the alignment period): an estimator that uses them has to find them in the data.
name: stress-stops
description: "paper-sim with six traffic-light stops of 20-60 s mid-drive"

start:                  # the authors' laboratory: NUDT, Changsha (not stated in the paper)
  lat_deg: 28.2
  lon_deg: 113.0
  height_m: 50.0        # ellipsoidal; Changsha lies about 50 m above sea level
  yaw_deg: 0.0          # vehicle attitude (0, 0, 0): level, heading North
  speed_mps: 0

profile:                # STRESS: paper-sim's drive with six traffic-light stops of 20-60 s mid-drive
  - {type: stop, duration_s: 780}
  # 1 m/s^2 up to 20 m/s as paper-sim (ramps of 2 s, 22 s in all)
  - {type: speed, to_mps: 20, accel_mps2: 1.0, ramp_s: 2}
  - {type: cruise, duration_s: 300}
  # braking at 1.5 m/s^2 (0.15 g, a comfortable stop at a light), 15.3 s from 20 m/s
  - {type: speed, to_mps: 0, accel_mps2: 1.5, ramp_s: 2}
  - {type: stop, duration_s: 30}
  - {type: speed, to_mps: 20, accel_mps2: 1.0, ramp_s: 2}
  - {type: cruise, duration_s: 300}
  - {type: speed, to_mps: 0, accel_mps2: 1.5, ramp_s: 2}
  - {type: stop, duration_s: 45}
  - {type: speed, to_mps: 20, accel_mps2: 1.0, ramp_s: 2}
  - {type: cruise, duration_s: 300}
  # the paper's right turn, 3 deg/s at 20 m/s
  - {type: turn, angle_deg: -90, rate_dps: 3, ramp_s: 3}
  - {type: cruise, duration_s: 300}
  - {type: speed, to_mps: 0, accel_mps2: 1.5, ramp_s: 2}
  - {type: stop, duration_s: 20}
  - {type: speed, to_mps: 20, accel_mps2: 1.0, ramp_s: 2}
  - {type: cruise, duration_s: 600}
  # the paper's left turn
  - {type: turn, angle_deg: 90, rate_dps: 3, ramp_s: 3}
  - {type: cruise, duration_s: 500}
  - {type: speed, to_mps: 0, accel_mps2: 1.5, ramp_s: 2}
  - {type: stop, duration_s: 60}
  - {type: speed, to_mps: 20, accel_mps2: 1.0, ramp_s: 2}
  - {type: cruise, duration_s: 500}
  - {type: speed, to_mps: 0, accel_mps2: 1.5, ramp_s: 2}
  - {type: stop, duration_s: 25}
  - {type: speed, to_mps: 20, accel_mps2: 1.0, ramp_s: 2}
  - {type: cruise, duration_s: 500}
  - {type: speed, to_mps: 0, accel_mps2: 1.5, ramp_s: 2}
  - {type: stop, duration_s: 40}
  - {type: speed, to_mps: 20, accel_mps2: 1.0, ramp_s: 2}
  - {type: cruise, duration_s: 400}

road:                   # flat: the paper lists no pitch manoeuvre
  start_grade_percent: 0
  grade: []

vehicle:                # quasi-static body attitude of a passenger car
  pitch_gradient_deg_per_g: 1.5   # nose up accelerating, down braking
  roll_gradient_deg_per_g: 4.0    # body rolls out of a turn

jolts:                  # the body on its suspension over a good (highway) road surface
  pitch_rms_deg: 0.2
  roll_rms_deg: 0.1
  heave_rms_m: 0.01
  band_hz: [1.0, 1.5]   # car body pitch and bounce modes
  components: 5
  full_speed_mps: 5     # jolts grow with speed, v^2 / (v^2 + 5^2), and vanish at rest
  seed: 2019

misalignment:           # paper: (0.5, 0.3, 1) deg = (pitch, roll, heading) as Chinese papers list them
  heading_deg: 1.0
  pitch_deg: 0.5
  roll_deg: 0.3

imu:                    # paper: gyro bias 0.01 deg/h, noise 0.0005 deg/sqrt(h); accelerometer 50 ug, 20 ug/sqrt(Hz); 100 Hz
  rate_hz: 100
  gyro_bias_dph: 0.01                     # 1-sigma, declared in dataset.yaml
  gyro_bias_true_dph: [0.01, 0.01, 0.01]  # the paper's set value on every axis
  gyro_arw_dpsh: 0.0005
  accel_bias_ug: 50
  accel_bias_true_ug: [50, 50, 50]
  accel_vrw_ugpsHz: 20

ldv:                    # paper: tilt error 1 deg, noise 0.02 m/s, 100 Hz (at the IMU epochs)
  wavelength_m: 532.0e-9
  design_tilt_deg: 70
  tilt_error_beam1_deg: 1.0
  tilt_error_beam2_deg: 1.0
  velocity_noise_mps: 0.02
  lever_arm_b_m: [0, 0.8, -0.3]   # under the floor, 0.8 m ahead of and 0.3 m below the IMU
  min_trackable_speed_mps: 0.05   # no Doppler signal below 5 cm/s: outputs 0, 0
  time_offset_s: 0

gnss:                   # paper: DGPS position accuracy 0.5 m (taken per axis); 10 Hz
  rate_hz: 10
  sigma_enu_m: [0.5, 0.5, 0.5]
  lever_arm_b_m: [0, 0.5, 1.2]    # roof antenna, 1.2 m above and 0.5 m ahead of the IMU
