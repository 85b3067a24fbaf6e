# Stress scenario for `ldvcal montecarlo`: realistic (scenarios/realistic.yaml, paper-sim's drive
# with realistic error processes) with one error process made hard, marked "STRESS" below;
# everything else is realistic's, with its reasons in docs/scenarios.md section 7b.
# Units are in the key names.
#
# Bias instability five times realistic's: gyro 0.01 deg/h, accelerometer 50 micro-g
# (realistic: 0.002 deg/h, 10 micro-g), correlation time 30 min (realistic: 1 h): the bias
# estimated in the static alignment no longer holds for the whole drive.
name: stress-bias-instability
description: "realistic with bias instability 0.01 deg/h and 50 micro-g, tau 1800 s"
declare_error_processes: false

start:                  # the authors' laboratory: NUDT, Changsha (not stated in the paper)
  lat_deg: 28.2
  lon_deg: 113.0
  height_m: 50.0        # ellipsoidal; Changsha lies about 50 m above sea level
  yaw_deg: 0.0          # vehicle attitude (0, 0, 0): level, heading North
  speed_mps: 0

profile:                # paper: static 780 s, 1 m/s^2 for 20 s, 1000 s, right 90, 1000 s, left 90, 2000 s
  - {type: stop, duration_s: 780}
  # 1 m/s^2 up to 20 m/s; the acceleration ramps in and out over 2 s (peak jerk 1 m/s^3),
  # so the speed-up takes 22 s and still gains exactly 20 m/s
  - {type: speed, to_mps: 20, accel_mps2: 1.0, ramp_s: 2}
  - {type: cruise, duration_s: 1000}
  # 90 deg at 20 m/s: 3 deg/s (radius 382 m, 0.11 g), yaw-rate ramps of 3 s, 33 s in all
  - {type: turn, angle_deg: -90, rate_dps: 3, ramp_s: 3}
  - {type: cruise, duration_s: 1000}
  - {type: turn, angle_deg: 90, rate_dps: 3, ramp_s: 3}
  - {type: cruise, duration_s: 2000}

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
  # error processes beyond the paper (docs/scenarios.md section 7b): a navigation-grade IMU
  gyro_bias_instability_dph: 0.01       # STRESS (realistic: 0.002)
  accel_bias_instability_ug: 50         # STRESS (realistic: 10)
  bias_correlation_s: 1800              # STRESS (realistic: 3600)
  gyro_scale_factor_ppm: 7              # 1-sigma, drawn per axis and seed
  accel_scale_factor_ppm: 45

ldv:                    # paper: tilt error 1 deg, noise 0.02 m/s, 100 Hz (at the IMU epochs)
  wavelength_m: 532.0e-9
  design_tilt_deg: 70
  tilt_error_beam1_deg: 1.0
  tilt_error_beam2_deg: 1.0
  velocity_noise_mps: 0.02
  lever_arm_b_m: [0, 0.8, -0.3]   # under the floor, 0.8 m ahead of and 0.3 m below the IMU
  min_trackable_speed_mps: 0.05   # no Doppler signal below 5 cm/s: outputs 0, 0
  time_offset_s: 0
  velocity_noise_rel: 0.0005      # per-beam noise 0.05 % of the frequency (speckle, spectral width)
  scale_wander_ppm: 0
  scale_wander_tau_s: 0

gnss:                   # DGPS at 10 Hz: white noise plus a slowly varying (Gauss-Markov) error
  rate_hz: 10
  sigma_enu_m: [0.3, 0.3, 0.5]          # white part; gnss.csv reports the total
  lever_arm_b_m: [0, 0.5, 1.2]    # roof antenna, 1.2 m above and 0.5 m ahead of the IMU
  markov_sigma_enu_m: [0.3, 0.3, 0.5]   # multipath, atmosphere: total 0.424/0.424/0.707 m
  markov_tau_s: 60
