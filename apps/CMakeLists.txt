add_executable(ldvcal_cli
  ldvcal/main.cpp
  ldvcal/cmd_simulate.cpp
  ldvcal/cmd_calibrate.cpp
  ldvcal/cmd_deadreckon.cpp
  ldvcal/cmd_demo.cpp
  ldvcal/cmd_montecarlo.cpp
  ldvcal/cmd_validate.cpp
  ldvcal/cmd_tabulate.cpp
  ldvcal/cmd_inspect.cpp)
set_target_properties(ldvcal_cli PROPERTIES OUTPUT_NAME ldvcal)
ldvcal_configure_target(ldvcal_cli)
target_link_libraries(ldvcal_cli PRIVATE ldvcal::ldvcal CLI11::CLI11 nlohmann_json::nlohmann_json)
install(TARGETS ldvcal_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
