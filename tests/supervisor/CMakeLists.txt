granular_add_gtest(test_supervisor
  SOURCES test_supervisor.cpp test_decisions.cpp test_cell_config.cpp test_commands.cpp test_gpr_models.cpp
  LIBS granular::supervisor granular::store nlohmann_json::nlohmann_json fmt::fmt
  LABELS unit)
