granular_add_gtest(test_adapters_gpr_models
  SOURCES test_gpr_models.cpp
  LIBS granular::adapters granular::supervisor granular::store fmt::fmt
  LABELS unit)
granular_add_gtest(test_adapters_balance_scale
  SOURCES test_balance_scale.cpp
  LIBS granular::adapters granular::balance granular::balance_sim
  LABELS unit)
