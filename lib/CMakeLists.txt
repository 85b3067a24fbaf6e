# Modules, bottom to top. Each lib/<module>/CMakeLists.txt calls ldvcal_add_module(); a module
# may name only modules above this line of it as dependencies.
add_subdirectory(core)
add_subdirectory(math)
add_subdirectory(geodesy)
add_subdirectory(sensors)
add_subdirectory(io)
add_subdirectory(ins)
add_subdirectory(inspection)
add_subdirectory(sim)
add_subdirectory(estimation)
add_subdirectory(config)
add_subdirectory(report)
add_subdirectory(evaluation)

# The umbrella target users link: ldvcal::ldvcal.
add_library(ldvcal INTERFACE)
add_library(ldvcal::ldvcal ALIAS ldvcal)
get_property(ldvcal_modules GLOBAL PROPERTY LDVCAL_MODULES)
target_link_libraries(ldvcal INTERFACE ${ldvcal_modules})
# Installed into the same export set as the modules: find_package(ldvcal) gives ldvcal::ldvcal
# and every ldvcal::<module> (docs/packaging.md).
set_target_properties(ldvcal PROPERTIES EXPORT_NAME ldvcal)
install(TARGETS ldvcal EXPORT ldvcalTargets)
