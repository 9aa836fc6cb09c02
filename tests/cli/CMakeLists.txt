granular_add_gtest(test_cli_supervisor_commands
  SOURCES test_supervisor_commands.cpp
  LIBS granular::test_cli_runner granular::cli_commands granular::adapters granular::supervisor granular::store nlohmann_json::nlohmann_json fmt::fmt
  LABELS unit)
granular_add_gtest(test_cli_scale_commands
  SOURCES test_scale_commands.cpp
  LIBS granular::test_cli_runner granular::cli_commands granular::balance_sim granular::supervisor nlohmann_json::nlohmann_json
  LABELS unit)
granular_add_gtest(test_cli_control_socket
  SOURCES test_control_socket.cpp
  LIBS granular::test_cli_runner granular::cli_commands granular::common
  LABELS unit)
granular_add_gtest(test_cli_cell_commands
  SOURCES test_cell_commands.cpp
  LIBS granular::test_cli_runner granular::cli_commands granular::adapters granular::egm granular::robot_sim
       granular::supervisor
  LABELS unit)
granular_add_gtest(test_cli_records_commands
  SOURCES test_records_commands.cpp
  LIBS granular::test_cli_runner granular::cli_commands granular::store SQLite::SQLite3 nlohmann_json::nlohmann_json
  LABELS unit)
