# inspection: plausibility checks of a dataset before calibration (`ldvcal inspect`,
# docs/inspect.md). checks.h is internal (not installed).
ldvcal_add_module(inspection
  SOURCES check_result.cpp context.cpp coverage_checks.cpp static_window_checks.cpp rest_checks.cpp
          motion_checks.cpp ldv_checks.cpp time_offset_checks.cpp gnss_checks.cpp inspect.cpp
  PUBLIC_DEPS ldvcal::io ldvcal::ins)
