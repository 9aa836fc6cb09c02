# The method through its ports, with the stand-in cell of tests/common/fake_cell.hpp.
granular_add_gtest(test_supervisor_method
  SOURCES test_supervisor.cpp test_decisions.cpp test_cell_config.cpp test_scoop_geometry.cpp
  LIBS granular::supervisor granular::store nlohmann_json::nlohmann_json fmt::fmt
  LABELS unit)
