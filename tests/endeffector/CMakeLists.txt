granular_add_gtest(test_endeffector_client
  SOURCES test_end_effector_client.cpp test_client_over_udp.cpp
  LIBS granular::endeffector granular::can
  LABELS unit)

# Against the real firmware application on the simulated board (firmware/boards/sim).
granular_add_gtest(test_endeffector_sim_board
  SOURCES test_client_with_sim_board.cpp
  LIBS granular::endeffector granular::can granular::firmware_sim
  LABELS unit)

# `granular scale calibrate|identify`'s procedures against the simulated board.
granular_add_gtest(test_endeffector_board_calibration
  SOURCES test_board_calibration.cpp
  LIBS granular::endeffector granular::can granular::firmware_sim
  LABELS unit)
