granular_add_gtest(test_world_model
  SOURCES test_height_field.cpp test_world.cpp test_scale.cpp test_material.cpp test_calibration.cpp
  LIBS granular::world granular::opencv_imgcodecs
  LABELS unit)
granular_add_gtest(test_world_mismatch SOURCES test_mismatch.cpp LIBS granular::world LABELS unit)
