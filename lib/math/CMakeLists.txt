ldvcal_add_module(math SOURCES rotation.cpp chi_square.cpp prior_variance.cpp PUBLIC_DEPS ldvcal::core)
