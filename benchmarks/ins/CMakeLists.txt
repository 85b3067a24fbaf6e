# ins benchmarks: cost per IMU sample of the mechanization and of the ideal IMU.
ldvcal_add_benchmark(ldvcal_bench_ins_mechanization mechanization_benchmark.cpp)
# The analytic trajectories of the tests drive it.
target_include_directories(ldvcal_bench_ins_mechanization PRIVATE ${PROJECT_SOURCE_DIR}/tests)
# Stops found in the data against the truth, per scenario (docs/stop-detection.md; a program,
# not a benchmark; it reads the stress scenarios from scenarios/).
add_executable(stop_detection_table stop_detection_table.cpp)
ldvcal_configure_target(stop_detection_table)
target_link_libraries(stop_detection_table PRIVATE ldvcal::ldvcal)
target_compile_definitions(stop_detection_table PRIVATE LDVCAL_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
