granular_add_gtest(test_motion_kinematics SOURCES test_kinematics.cpp LIBS granular::motion LABELS unit)
granular_add_gtest(test_motion_trajectory SOURCES test_trajectory.cpp LIBS granular::motion LABELS unit)
granular_add_gtest(test_motion_primitives SOURCES test_primitives.cpp test_dmp.cpp LIBS granular::motion yaml-cpp LABELS unit)
granular_add_gtest(test_motion_pile_strokes SOURCES test_pile_strokes.cpp LIBS granular::motion LABELS unit)
