# ins tests: see the ldvcal_add_test() call added here
ldvcal_add_test(ins mechanization_test.cpp)
# The ideal IMU (inverse mechanization) and the analytic test trajectories feed the tests.
target_link_libraries(ldvcal_test_ins PRIVATE ldvcal::sim)
target_include_directories(ldvcal_test_ins PRIVATE ${PROJECT_SOURCE_DIR}/tests)
# Initial alignment and dead reckoning.
ldvcal_add_test(ins alignment_test.cpp dead_reckoning_test.cpp)
# Stops found in the data (a synthetic drive and a short simulated one).
ldvcal_add_test(ins stop_detection_test.cpp)
