# config tests: the calibrate configuration file (defaults, every key, errors, echo).
ldvcal_add_test(config calibrate_config_test.cpp)
