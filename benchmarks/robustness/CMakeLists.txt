# Faulty data that must still calibrate (issue #8): the fault table of docs/results.md
# "Robustness" (a program, not a benchmark; it reads the stress scenarios from scenarios/).
add_executable(fault_table fault_table.cpp)
ldvcal_configure_target(fault_table)
target_link_libraries(fault_table PRIVATE ldvcal::ldvcal)
target_compile_definitions(fault_table PRIVATE LDVCAL_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
