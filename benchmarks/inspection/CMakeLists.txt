# The plausibility checks on a whole drive (a program, not a benchmark: docs/inspect.md).
add_executable(inspect_drive inspect_drive.cpp)
ldvcal_configure_target(inspect_drive)
target_link_libraries(inspect_drive PRIVATE ldvcal::ldvcal)
