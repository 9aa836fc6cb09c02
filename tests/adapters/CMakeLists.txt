granular_add_gtest(test_adapters_gpr_models
  SOURCES test_gpr_models.cpp test_seen_scoop_model.cpp
  LIBS granular::adapters granular::supervisor granular::store fmt::fmt
  LABELS unit)
granular_add_gtest(test_adapters_balance_scale
  SOURCES test_balance_scale.cpp
  LIBS granular::adapters granular::balance granular::balance_sim granular::world
  LABELS unit)
granular_add_gtest(test_adapters_motion_safety
  SOURCES test_motion_safety.cpp
  LIBS granular::adapters granular::motion
  LABELS unit)
granular_add_gtest(test_adapters_cell_check
  SOURCES test_cell_check.cpp
  LIBS granular::adapters granular::supervisor granular::motion
  LABELS unit)
