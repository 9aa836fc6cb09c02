# Whole dispenses on the in-process simulated cell (each trains its models first).
granular_add_gtest(test_cell_simulated TIMEOUT 600 SOURCES test_simulated_cell.cpp
  LIBS granular::cell granular::adapters granular::supervisor granular::world LABELS integration slow)

# The dispensing grid on the in-process cell (minutes): label slow. The models are trained
# once, by `granular train`, into a store file (the CTest fixture cell_grid_store); every
# grid case (one process each) copies that store and dispenses on its own world. Run alone
# (without the fixture's file) the grid trains its own store first.
set(GRANULAR_GRID_STORE ${CMAKE_CURRENT_BINARY_DIR}/grid-store.sqlite)
add_test(NAME CellGrid.TrainSharedStore
  COMMAND sh -c "rm -f \"$1\" \"$1-wal\" \"$1-shm\" && \"$0\" train --trials 24 --seed 5 --store \"$1\""
          $<TARGET_FILE:granular> ${GRANULAR_GRID_STORE})
set_tests_properties(CellGrid.TrainSharedStore PROPERTIES FIXTURES_SETUP cell_grid_store LABELS "integration;slow"
                     TIMEOUT 1200)

add_executable(test_cell_grid test_dispense_grid.cpp)
target_link_libraries(test_cell_grid PRIVATE granular::cell granular::adapters granular::supervisor granular::world
                      GTest::gtest GTest::gtest_main)
target_compile_definitions(test_cell_grid PRIVATE GRANULAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  GRANULAR_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_compile_options(test_cell_grid PRIVATE -UNDEBUG)
granular_warnings(test_cell_grid)
# Set by hand, not by granular_add_gtest: gtest_discover_tests flattens a list-valued LABELS
# into its PROPERTIES pairs, so the grid keeps the one label `slow` (it runs with -L slow).
gtest_discover_tests(test_cell_grid
  PROPERTIES LABELS slow TIMEOUT 1200 FIXTURES_REQUIRED cell_grid_store
             ENVIRONMENT "GRANULAR_GRID_STORE=${GRANULAR_GRID_STORE}"
  DISCOVERY_TIMEOUT 60)

# World mismatches on the simulated cell: opens cells and looks at their world and board
# (no dispense; under 2 s).
granular_add_gtest(test_cell_mismatch SOURCES test_mismatch.cpp
  LIBS granular::cell granular::supervisor granular::world LABELS unit)

# The camera calibrated on chessboards rendered through the world's camera (turned, a
# distorting lens), perception through the calibration, and two dispenses with it.
granular_add_gtest(test_cell_camera SOURCES test_camera_calibration.cpp
  LIBS granular::test_cli_runner granular::cell granular::adapters granular::supervisor granular::world granular::perception
       granular::opencv_imgcodecs
  LABELS integration)

# Safe operation on the in-process cell: a stop request during a dispense, the next
# dispense after it, a keep-out box (two baseline dispenses: some seconds).
granular_add_gtest(test_cell_safe_stop SOURCES test_safe_stop.cpp
  LIBS granular::cell granular::adapters granular::supervisor granular::world LABELS integration)

granular_add_gtest(test_cell_rack SOURCES test_rack.cpp
  LIBS granular::cell granular::supervisor granular::world LABELS integration)
