# The optional error-process keys of SPEC §3 (its example values), beside a total DGPS sigma.
imu:
  gyro_bias_instability_dph: 0.002   # 1-sigma of a first-order Gauss-Markov bias wander
  accel_bias_instability_ug: 10
  bias_correlation_s: 3600           # its correlation time
  gyro_scale_factor_ppm: 10          # 1-sigma of the scale factor errors
  accel_scale_factor_ppm: 60
ldv:
  velocity_noise_rel: 0.0005         # per-beam noise proportional to the frequency (fraction)
gnss:
  sigma_enu_m: [0.5, 0.5, 0.8]
  markov_sigma_enu_m: [0.3, 0.3, 0.5]  # time-correlated (first-order Gauss-Markov) part of the error
  markov_tau_s: 60                     # its correlation time
