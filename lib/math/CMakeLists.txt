ldvcal_add_module(math SOURCES rotation.cpp chi_square.cpp PUBLIC_DEPS ldvcal::core)
