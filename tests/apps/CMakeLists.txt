# The `ldvcal` command line against the bad-input corpus (issue #8), and `ldvcal demo` on a tiny
# drive (demo_cli_test.cpp): the tests run the built
# binary, whose path they get at compile time, so the binary is built first.
add_executable(ldvcal_test_apps cli_corpus_test.cpp demo_cli_test.cpp)
ldvcal_configure_target(ldvcal_test_apps)
target_link_libraries(ldvcal_test_apps PRIVATE ldvcal::io GTest::gtest_main GTest::gmock nlohmann_json::nlohmann_json)
# io/io_test_util.h: the corpus paths, scratch directories and file helpers of the io tests.
target_include_directories(ldvcal_test_apps PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(ldvcal_test_apps PRIVATE
  LDVCAL_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  LDVCAL_CLI="$<TARGET_FILE:ldvcal_cli>")
add_dependencies(ldvcal_test_apps ldvcal_cli)
gtest_discover_tests(ldvcal_test_apps DISCOVERY_TIMEOUT 60 PROPERTIES LABELS apps)

# The plausibility corpus of issue #14 (tests/inspection/plausibility_corpus.h) through the
# built binary: `calibrate` and `inspect` on each fault put into a short simulated drive.
add_executable(ldvcal_test_apps_plausibility plausibility_corpus_test.cpp)
ldvcal_configure_target(ldvcal_test_apps_plausibility)
target_link_libraries(ldvcal_test_apps_plausibility PRIVATE ldvcal::sim ldvcal::inspection GTest::gtest_main
  GTest::gmock nlohmann_json::nlohmann_json)
target_include_directories(ldvcal_test_apps_plausibility PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(ldvcal_test_apps_plausibility PRIVATE
  LDVCAL_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  LDVCAL_CLI="$<TARGET_FILE:ldvcal_cli>")
add_dependencies(ldvcal_test_apps_plausibility ldvcal_cli)
gtest_discover_tests(ldvcal_test_apps_plausibility DISCOVERY_TIMEOUT 60 PROPERTIES LABELS apps)

# `ldvcal calibrate DIR1 DIR2 --method smoother` end to end (docs/joint-calibration.md).
add_test(NAME apps.JointCalibrateCli.SmokeTest
  COMMAND ${CMAKE_COMMAND} -DLDVCAL=$<TARGET_FILE:ldvcal_cli>
    -DSCENARIO=${PROJECT_SOURCE_DIR}/tests/data/evaluation/tiny.yaml
    -DOUT=${CMAKE_CURRENT_BINARY_DIR}/joint_calibrate
    -P ${CMAKE_CURRENT_SOURCE_DIR}/joint_calibrate_cli.cmake)
set_tests_properties(apps.JointCalibrateCli.SmokeTest PROPERTIES LABELS apps TIMEOUT 300)
