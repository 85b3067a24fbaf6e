# Micro-benchmarks (Google Benchmark), one program per module, and whole-drive programs.
# ldvcal_add_benchmark(<name> <sources...>)
function(ldvcal_add_benchmark name)
  add_executable(${name} ${ARGN})
  ldvcal_configure_target(${name})
  target_link_libraries(${name} PRIVATE ldvcal::ldvcal benchmark::benchmark)
endfunction()

add_subdirectory(io)
add_subdirectory(ins)
add_subdirectory(sim)
add_subdirectory(estimation)
add_subdirectory(evaluation)
add_subdirectory(robustness)
