granular_add_gtest(test_can_transports
  SOURCES test_in_memory_bus.cpp test_udp_bus.cpp test_wire_and_factory.cpp test_socketcan_errors.cpp
  LIBS granular::can
  LABELS unit)
