granular_add_gtest(test_endeffector
  SOURCES test_end_effector_client.cpp
  LIBS granular::endeffector granular::can
  LABELS unit)
