granular_add_gtest(test_common_clock SOURCES test_clock.cpp LIBS granular::common LABELS unit)
