# host/cli: the `granular` program and the composition root: the one place that links the
# host libraries with hil/ (the in-process simulated cell, the rig's commands). Each library
# contributes its subcommands through an add_*_commands(CLI::App&) function; main.cpp only
# wires them and maps errors to exit codes.
configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/granular/cli/version.hpp @ONLY)

# `granular dispense | status | train | store`: the supervisor's commands over CellBackends;
# `granular scale`: an MT-SICS laboratory balance (host/balance) and the board's load cell
# (calibrate, identify: host/endeffector); `granular stop`, `cell check`, `teach` and the run
# logs; `granular records`: the dosing records (verify, list, export).
add_library(granular_cli_commands STATIC src/supervisor_commands.cpp src/scale_commands.cpp
            src/control_socket.cpp src/run_log.cpp src/cell_commands.cpp src/records_commands.cpp)
add_library(granular::cli_commands ALIAS granular_cli_commands)
target_include_directories(granular_cli_commands PUBLIC include)
target_link_libraries(granular_cli_commands PUBLIC granular::supervisor CLI11::CLI11
                      PRIVATE granular::balance granular::endeffector granular::can
                              granular::adapters granular::egm fmt::fmt
                              nlohmann_json::nlohmann_json spdlog::spdlog)
granular_warnings(granular_cli_commands)

add_executable(granular src/main.cpp)
target_include_directories(granular PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(granular PRIVATE
  granular::common granular::protocol granular::gpr granular::motion granular::perception
  granular::supervisor granular::adapters granular::hardware granular::cli_commands granular::eval
  granular::cell granular::world granular::rig_cli granular::server
  CLI11::CLI11 fmt::fmt)
set_target_properties(granular PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
granular_warnings(granular)
