granular_add_gtest(test_robot_sim SOURCES test_simulated_controller.cpp LIBS granular::robot_sim LABELS unit)
