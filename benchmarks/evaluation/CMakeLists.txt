# evaluation benchmarks
# Whole-drive cost of the smoother and the filter against drive length (1, 2, 5, 10 h), one
# child process per length for its peak memory (docs/evaluation.md "Whole-drive benchmarks").
add_executable(whole_drive_growth whole_drive_growth.cpp)
ldvcal_configure_target(whole_drive_growth)
target_link_libraries(whole_drive_growth PRIVATE ldvcal::ldvcal)
