# host/egm: ABB Externally Guided Motion, host (sensor) side: our own abb.egm schema
# (proto/granular/egm/egm.proto, written from docs/reference/egm.md), UDP and in-memory transports,
# the reply protocol and the blocking trajectory executor.
add_library(granular_egm_proto STATIC proto/granular/egm/egm.proto)
protobuf_generate(TARGET granular_egm_proto LANGUAGE cpp
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}/proto)
target_include_directories(granular_egm_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated
                           ${CMAKE_CURRENT_BINARY_DIR}/generated/proto)
target_link_libraries(granular_egm_proto PUBLIC protobuf::libprotobuf)

add_library(granular_egm STATIC src/transport.cpp src/protocol.cpp src/client.cpp)
add_library(granular::egm ALIAS granular_egm)
target_include_directories(granular_egm PUBLIC include)
target_link_libraries(granular_egm PUBLIC granular_egm_proto granular::motion granular::common PRIVATE fmt::fmt)
granular_warnings(granular_egm)
