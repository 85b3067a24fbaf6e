# Faulty data that must still calibrate (issue #8): simulator faults through the batch smoother.
# It needs the simulator and the estimators, so it links the umbrella library.
add_executable(ldvcal_test_robustness fault_calibration_test.cpp)
ldvcal_configure_target(ldvcal_test_robustness)
target_link_libraries(ldvcal_test_robustness PRIVATE ldvcal::ldvcal GTest::gtest_main)
gtest_discover_tests(ldvcal_test_robustness DISCOVERY_TIMEOUT 60 PROPERTIES LABELS robustness)
