# The method through its ports, with the stand-in cell of tests/common/fake_cell.hpp.
granular_add_gtest(test_supervisor_method
  SOURCES test_supervisor.cpp test_decisions.cpp test_cell_config.cpp test_scoop_geometry.cpp
  LIBS granular::supervisor granular::store nlohmann_json::nlohmann_json fmt::fmt
  LABELS unit)

# The cell file's safe-operation keys (robot.speed_scale, keep_out).
granular_add_gtest(test_supervisor_cell_safety SOURCES test_cell_safety.cpp
  LIBS granular::supervisor LABELS unit)
