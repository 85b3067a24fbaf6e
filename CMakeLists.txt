cmake_minimum_required(VERSION 3.25)
project(ldvcal VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Janus LDV / SINS / DGPS calibration by batch least squares")

# No global flags: every setting below is attached to our own targets.
option(LDVCAL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(LDVCAL_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(LDVCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(LDVCAL_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang only, scripts/fuzz.sh)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(LdvcalTargets)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(GeographicLib REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(lib)
add_subdirectory(apps)

# Installation: headers, the module libraries, the `ldvcal` tool and a CMake package, so that
# another project can find_package(ldvcal) and link ldvcal::ldvcal (docs/packaging.md).
include(CMakePackageConfigHelpers)
set(LDVCAL_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/ldvcal")
install(DIRECTORY include/ldvcal DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}"
  FILES_MATCHING PATTERN "*.h")
install(EXPORT ldvcalTargets NAMESPACE ldvcal:: DESTINATION "${LDVCAL_INSTALL_CMAKEDIR}")
configure_package_config_file(cmake/ldvcalConfig.cmake.in
  "${PROJECT_BINARY_DIR}/ldvcalConfig.cmake" INSTALL_DESTINATION "${LDVCAL_INSTALL_CMAKEDIR}")
# SameMajorVersion: an installed 0.y.z satisfies find_package(ldvcal 0.w) for w <= y, never 1.x.
write_basic_package_version_file("${PROJECT_BINARY_DIR}/ldvcalConfigVersion.cmake"
  COMPATIBILITY SameMajorVersion)
# Our FindGeographicLib.cmake ships beside the config, which puts it on CMAKE_MODULE_PATH:
# Debian's GeographicLib ships no CMake config and its own find module defines no target.
install(FILES
    "${PROJECT_BINARY_DIR}/ldvcalConfig.cmake"
    "${PROJECT_BINARY_DIR}/ldvcalConfigVersion.cmake"
    cmake/FindGeographicLib.cmake
  DESTINATION "${LDVCAL_INSTALL_CMAKEDIR}")
# The built-in scenarios as files, to copy and edit (LoadScenario reads them by path).
install(FILES scenarios/paper-sim.yaml scenarios/paper-drive.yaml
  scenarios/stress-large-misalignment.yaml scenarios/stress-gnss-outliers.yaml
  scenarios/stress-gnss-outage.yaml scenarios/stress-ldv-dropouts.yaml
  scenarios/stress-ldv-time-offset.yaml scenarios/stress-lever-arms.yaml
  scenarios/realistic.yaml scenarios/realistic-declared.yaml
  scenarios/stress-gnss-markov-short.yaml scenarios/stress-gnss-markov-long.yaml
  scenarios/stress-gnss-rtk.yaml scenarios/stress-bias-instability.yaml
  scenarios/stress-ldv-scale-wander.yaml scenarios/stress-stops.yaml scenarios/stress-unequal-tilts.yaml
  DESTINATION "${CMAKE_INSTALL_DATADIR}/ldvcal/scenarios")

if(LDVCAL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(LDVCAL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()

if(LDVCAL_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
