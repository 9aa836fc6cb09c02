# shared/: what the board and the host must agree on (the CAN protocol). Freestanding C++:
# no heap, no exceptions, no RTTI, no OS headers. Depends on nothing.
add_library(granular_protocol STATIC src/codec.cpp)
add_library(granular::protocol ALIAS granular_protocol)
target_include_directories(granular_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(granular_protocol PUBLIC cxx_std_20)
granular_werror(granular_protocol)
target_compile_options(granular_protocol PRIVATE -fno-exceptions -fno-rtti)

# Host only: the generator of the DBC and of the protocol document's message table, and the
# `dbc` target that regenerates the committed shared/granular.dbc and shared/PROTOCOL.md.
if(NOT CMAKE_CROSSCOMPILING AND NOT GRANULAR_FUZZ_ONLY)
  add_library(granular_protocol_docs STATIC tools/protocol_docs.cpp)
  add_library(granular::protocol_docs ALIAS granular_protocol_docs)
  target_include_directories(granular_protocol_docs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tools)
  target_link_libraries(granular_protocol_docs PUBLIC granular_protocol)
  granular_werror(granular_protocol_docs)

  add_executable(granular_protocol_gen tools/protocol_gen.cpp)
  target_link_libraries(granular_protocol_gen PRIVATE granular_protocol_docs)
  granular_werror(granular_protocol_gen)

  add_custom_target(dbc
    COMMAND granular_protocol_gen --dbc ${CMAKE_CURRENT_SOURCE_DIR}/granular.dbc
                                  --doc ${CMAKE_CURRENT_SOURCE_DIR}/PROTOCOL.md
    DEPENDS granular_protocol_gen
    COMMENT "Regenerating shared/granular.dbc and the message table of shared/PROTOCOL.md"
    VERBATIM)
endif()
