# config tests: the calibrate configuration file (defaults, every key, errors, echo).
ldvcal_add_test(config calibrate_config_test.cpp gnss_sigma_override_test.cpp)
