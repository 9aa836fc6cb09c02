granular_add_gtest(test_cell TIMEOUT 600 SOURCES test_simulated_cell.cpp
  LIBS granular::cell granular::supervisor granular::world LABELS unit)
# The dispensing grid on the in-process cell (minutes): label slow.
granular_add_gtest(test_cell_grid TIMEOUT 1200 SOURCES test_dispense_grid.cpp
  LIBS granular::cell granular::supervisor granular::world LABELS slow)
