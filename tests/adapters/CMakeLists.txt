granular_add_gtest(test_adapters_gpr_models
  SOURCES test_gpr_models.cpp
  LIBS granular::adapters granular::supervisor granular::store fmt::fmt
  LABELS unit)
