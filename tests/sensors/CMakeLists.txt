ldvcal_add_test(sensors janus_ldv_test.cpp)
ldvcal_add_test(sensors measurements_test.cpp)
