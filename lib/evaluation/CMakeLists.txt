# evaluation: Monte Carlo of the calibration methods, consistency statistics (NEES, chi-square
# bounds), the Cramér-Rao bound and the reports `ldvcal montecarlo` writes.
ldvcal_add_module(evaluation SOURCES consistency.cpp monte_carlo.cpp crlb.cpp report.cpp
  PUBLIC_DEPS ldvcal::estimation ldvcal::sim ldvcal::ins ldvcal::io
  PRIVATE_DEPS nlohmann_json::nlohmann_json Threads::Threads)
