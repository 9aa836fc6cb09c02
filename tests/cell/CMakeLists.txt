granular_add_gtest(test_cell TIMEOUT 600 SOURCES test_simulated_cell.cpp
  LIBS granular::cell granular::supervisor granular::world LABELS unit)
