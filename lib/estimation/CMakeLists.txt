# estimation: not built yet
# The paper's Kalman filter (methods A and C) and fixed-point calibration (method B).
ldvcal_add_module(estimation SOURCES kf_error_model.cpp kalman_calibrator.cpp fixed_point_calibrator.cpp
  PUBLIC_DEPS ldvcal::ins ldvcal::io)
# The batch smoother: one nonlinear least-squares problem over the whole drive (Ceres).
ldvcal_add_module(estimation SOURCES ecef_earth.cpp ecef_state.cpp so3_manifold.cpp
  preintegration.cpp imu_factor.cpp ldv_factor.cpp gnss_factor.cpp static_factor.cpp bias_factor.cpp
  smoother_initialization.cpp chain_covariance.cpp gauss_markov.cpp
  smoother_problem.cpp smoother_bias_wander.cpp smoother_covariance.cpp smoother_scale_factors.cpp smoother_outputs.cpp smoother_convergence.cpp smoother.cpp joint_smoother.cpp
  PUBLIC_DEPS Ceres::ceres ldvcal::ins ldvcal::io)
ldvcal_add_module(estimation SOURCES residual_whiteness.cpp level_stationarity.cpp beam_tilt_check.cpp)
