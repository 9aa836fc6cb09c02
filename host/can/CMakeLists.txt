# host/can: the CanBus interface and its transports (in-memory, UDP across processes,
# SocketCAN) and the URI factory. Depends on shared/ (CanFrame) and host/common.
add_library(granular_can STATIC
  src/in_memory_bus.cpp src/wire_format.cpp src/udp_can_bus.cpp src/socketcan_bus.cpp
  src/bus_factory.cpp)
add_library(granular::can ALIAS granular_can)
target_include_directories(granular_can PUBLIC include)
target_link_libraries(granular_can PUBLIC granular::protocol granular::common)
granular_warnings(granular_can)
