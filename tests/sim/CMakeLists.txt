# sim tests: see the ldvcal_add_test() call added here
ldvcal_add_test(sim ideal_imu_test.cpp)
# tests/sim/analytic_trajectories.h is shared with the ins tests: include it as "sim/...".
target_include_directories(ldvcal_test_sim PRIVATE ${PROJECT_SOURCE_DIR}/tests)
# The road simulator, its sensor models and scenarios (and, end to end, the mechanization).
ldvcal_add_test(sim end_to_end_test.cpp road_trajectory_test.cpp scenario_test.cpp sensor_simulation_test.cpp
  simulate_test.cpp smooth_profile_test.cpp)
target_link_libraries(ldvcal_test_sim PRIVATE ldvcal::ins GeographicLib::GeographicLib)
target_compile_definitions(ldvcal_test_sim PRIVATE LDVCAL_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
# The simulator's faults (DGPS outliers and outages, LDV dropouts) and the shipped scenario files.
ldvcal_add_test(sim fault_simulation_test.cpp)
# The error processes beyond white noise: Gauss-Markov DGPS error, bias instability, scale
# factors, the LDV's proportional noise and scale wander; stream independence.
ldvcal_add_test(sim error_process_test.cpp)
