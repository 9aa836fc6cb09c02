granular_add_gtest(test_endeffector
  SOURCES test_end_effector_client.cpp test_client_over_udp.cpp
  LIBS granular::endeffector granular::can
  LABELS unit)
