granular_add_gtest(test_common_clock SOURCES test_clock.cpp LIBS granular::common LABELS unit)
granular_add_gtest(test_common_stop SOURCES test_stop.cpp LIBS granular::common LABELS unit)
