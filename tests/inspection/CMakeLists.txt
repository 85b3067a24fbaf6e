# inspection tests: every check on a short simulated drive, clean and with each plausibility
# fault of the corpus put in (tests/data/inspection/short.yaml); the built-in and stress
# scenarios, shortened, pass without an error or a false warning.
ldvcal_add_test(inspection inspection_test.cpp)
target_link_libraries(ldvcal_test_inspection PRIVATE ldvcal::sim)
target_include_directories(ldvcal_test_inspection PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(ldvcal_test_inspection PRIVATE LDVCAL_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
