ldvcal_add_test(math rotation_test.cpp chi_square_test.cpp prior_variance_test.cpp)
