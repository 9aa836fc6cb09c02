granular_add_gtest(test_endeffector_client
  SOURCES test_end_effector_client.cpp test_client_over_udp.cpp
  LIBS granular::endeffector granular::can
  LABELS unit)

# Against the real firmware application on the simulated board (firmware/boards/sim).
granular_add_gtest(test_endeffector_sim_board
  SOURCES test_client_with_sim_board.cpp
  LIBS granular::endeffector granular::can granular::firmware_sim
  LABELS unit)
