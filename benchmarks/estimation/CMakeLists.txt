# estimation benchmarks
# Batch smoother: whole-drive timing (paper-sim files -> covariance).
ldvcal_add_benchmark(whole_drive_smoother whole_drive_smoother.cpp)
# Batch smoother: Monte Carlo against the filter on paper-sim (docs/results.md "Batch smoother").
ldvcal_add_benchmark(smoother_monte_carlo smoother_monte_carlo.cpp)
# Batch smoother: preintegration per sample and each factor with Jacobians.
ldvcal_add_benchmark(smoother_factors_benchmark smoother_factors_benchmark.cpp)
# The paper's methods A, B, C: whole-drive timing on paper-sim and the filter's inner steps.
ldvcal_add_benchmark(kf_benchmark kf_benchmark.cpp)
# The tables of docs/results.md "Paper methods (A, B, C)" (a program, not a benchmark).
add_executable(paper_methods_table paper_methods_table.cpp)
ldvcal_configure_target(paper_methods_table)
target_link_libraries(paper_methods_table PRIVATE ldvcal::ldvcal)
ldvcal_add_benchmark(residual_whiteness_benchmark residual_whiteness_benchmark.cpp)
# Joint calibration of several drives: sigma against N, NEES, the agreement test's rejection
# rate (docs/results.md "Joint calibration of several drives"; a program, not a benchmark).
add_executable(joint_monte_carlo joint_monte_carlo.cpp)
ldvcal_configure_target(joint_monte_carlo)
target_link_libraries(joint_monte_carlo PRIVATE ldvcal::ldvcal)
