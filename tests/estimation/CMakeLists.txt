# estimation tests: see the ldvcal_add_test() call added here
# The paper's Kalman filter (methods A, C) and fixed-point calibration (method B).
ldvcal_add_test(estimation kf_error_model_test.cpp kf_calibrator_test.cpp kf_fixed_point_test.cpp)
# The batch smoother: factors, preintegration, end-to-end on simulated drives.
ldvcal_add_test(estimation smoother_factors_test.cpp preintegration_test.cpp smoother_test.cpp
  chain_covariance_test.cpp gauss_markov_test.cpp)
target_link_libraries(ldvcal_test_estimation PRIVATE ldvcal::sim)
ldvcal_add_test(estimation residual_whiteness_test.cpp level_stationarity_test.cpp)
# Identifiability: the equal-beam-tilt check and what the smoother's output says it determined.
ldvcal_add_test(estimation beam_tilt_check_test.cpp smoother_identifiability_test.cpp)
# The smoother's static factors in the stops found in the data, and the filter's ZUPTs there.
ldvcal_add_test(estimation smoother_stops_test.cpp kf_stops_test.cpp)
# Where a solve stops (smoother_convergence.h).
ldvcal_add_test(estimation smoother_convergence_test.cpp)
# An IMU bias instability dataset.yaml leaves unknown: found in the drive and estimated.
ldvcal_add_test(estimation smoother_bias_wander_test.cpp)
# Several drives in one problem: the shared LDV parameters and the agreement test.
ldvcal_add_test(estimation joint_smoother_test.cpp)
