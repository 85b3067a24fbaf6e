# Settings shared by every target of ours (never by third-party code).

# ldvcal_configure_target(<target>): C++17, warnings as errors, optional sanitizers.
function(ldvcal_configure_target target)
  target_compile_features(${target} PUBLIC cxx_std_17)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror)
  if(LDVCAL_SANITIZE)
    target_compile_options(${target} PRIVATE
      -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
      # GCC 12 reports false maybe-uninitialized warnings inside libstdc++ (std::regex,
      # std::function) once ASan instruments it (GCC bug 105562); they are not ours.
      $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
    # Eigen 3.4 (Memory.h) stops trusting glibc's 16-byte malloc alignment when it sees
    # __SANITIZE_ADDRESS__ and switches to its hand-made aligned malloc, which stores the raw
    # pointer in front of each block. Debian's libceres is built without ASan and allocates
    # Eigen storage with plain malloc, so a matrix allocated in libceres and freed in our code
    # (ceres::GradientChecker::ProbeResults, Covariance blocks) reads 8 bytes before the block.
    # glibc on x86-64 does align malloc to 16 bytes, so restoring the ABI libceres was built
    # with is both correct and required.
    target_compile_definitions(${target} PRIVATE EIGEN_MALLOC_ALREADY_ALIGNED=1)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# ldvcal_add_module(<module> SOURCES <files...> [PUBLIC_DEPS <targets...>] [PRIVATE_DEPS <targets...>])
# One static library per module, ldvcal_<module>, so that the module graph is explicit and
# enforced by the linker: a module may depend only on the modules below it.
function(ldvcal_add_module module)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target ldvcal_${module})
  if(TARGET ${target})
    # A second call in the same module adds sources and dependencies (one call per concept).
    target_sources(${target} PRIVATE ${ARG_SOURCES})
    target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
    return()
  endif()
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(ldvcal::${module} ALIAS ${target})
  ldvcal_configure_target(${target})
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${module})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC Eigen3::Eigen ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  set_property(GLOBAL APPEND PROPERTY LDVCAL_MODULES ${target})
  # Installed as ldvcal::<module> through the export set of the CMake package (docs/packaging.md).
  # A static library's PRIVATE dependencies are exported too, as $<LINK_ONLY:...>, so
  # ldvcalConfig.cmake must find every third-party package a module links, private or not.
  install(TARGETS ${target} EXPORT ldvcalTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

# ldvcal_add_test(<module> <sources...>): one GoogleTest executable per module, linked to that
# module's library (and so to the modules below it) only. Further calls for the same module add
# their sources to it.
function(ldvcal_add_test module)
  set(target ldvcal_test_${module})
  if(TARGET ${target})
    target_sources(${target} PRIVATE ${ARGN})
    return()
  endif()
  add_executable(${target} ${ARGN})
  ldvcal_configure_target(${target})
  target_link_libraries(${target} PRIVATE ldvcal::${module} GTest::gtest_main GTest::gmock)
  target_compile_definitions(${target} PRIVATE
    LDVCAL_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${module})
endfunction()
