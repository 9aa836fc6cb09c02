# host/cli: the `granular` program. Each library contributes its subcommands through an
# add_*_commands(CLI::App&) function; main.cpp only wires them and maps errors to exit codes.
configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/granular/cli/version.hpp @ONLY)
add_executable(granular src/main.cpp)
target_include_directories(granular PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(granular PRIVATE granular::common granular::protocol CLI11::CLI11 fmt::fmt)
target_link_libraries(granular PRIVATE granular::gpr)
target_link_libraries(granular PRIVATE granular::motion)
target_link_libraries(granular PRIVATE granular::eval granular::supervisor)
set_target_properties(granular PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(granular PRIVATE granular::perception)
granular_warnings(granular)
target_link_libraries(granular PRIVATE granular::rig_cli granular::rig_hardware)
target_link_libraries(granular PRIVATE granular::cell granular::supervisor)
