# evaluation: Monte Carlo of the calibration methods, consistency statistics (NEES, chi-square
# bounds), the Cramér-Rao bound, the reports `ldvcal montecarlo` writes, campaign shards and their
# merge, validation of a calibration on another drive, and the table of several calibrations.
ldvcal_add_module(evaluation SOURCES consistency.cpp monte_carlo.cpp crlb.cpp report.cpp campaign_parts.cpp
  validation.cpp calibration_table.cpp
  PUBLIC_DEPS ldvcal::estimation ldvcal::sim ldvcal::ins ldvcal::io
  PRIVATE_DEPS nlohmann_json::nlohmann_json Threads::Threads)
