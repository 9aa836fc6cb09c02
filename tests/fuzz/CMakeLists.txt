# tests/fuzz: libFuzzer targets (clang only). Built by the `fuzz` preset (GRANULAR_FUZZ_ONLY).
# Each target runs as a CTest test (label fuzz) for a bounded time and fails on a crash,
# a sanitizer report or a broken property.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(STATUS "tests/fuzz: skipped (needs clang, got ${CMAKE_CXX_COMPILER_ID})")
  return()
endif()

set(GRANULAR_FUZZ_SECONDS 60 CACHE STRING "Duration of each bounded fuzz run in CTest")
set(GRANULAR_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)

# The decoder must be instrumented too, so the fuzzer build compiles the protocol sources
# itself rather than linking the uninstrumented granular_protocol.
add_executable(fuzz_protocol_decoder fuzz_protocol_decoder.cpp
               ${PROJECT_SOURCE_DIR}/shared/src/codec.cpp)
target_include_directories(fuzz_protocol_decoder PRIVATE ${PROJECT_SOURCE_DIR}/shared/include)
target_compile_options(fuzz_protocol_decoder PRIVATE ${GRANULAR_FUZZ_FLAGS} -UNDEBUG)
target_link_options(fuzz_protocol_decoder PRIVATE ${GRANULAR_FUZZ_FLAGS})
granular_werror(fuzz_protocol_decoder)

file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/corpus_protocol_decoder)
add_test(NAME fuzz_protocol_decoder
         COMMAND fuzz_protocol_decoder -max_total_time=${GRANULAR_FUZZ_SECONDS} -seed=1
                 -print_final_stats=1 ${CMAKE_CURRENT_BINARY_DIR}/corpus_protocol_decoder)
set_tests_properties(fuzz_protocol_decoder PROPERTIES LABELS fuzz TIMEOUT 240)

# The MT-SICS line parser of host/balance (protocol.cpp uses the standard library alone).
add_executable(fuzz_balance_parser fuzz_balance_parser.cpp
               ${PROJECT_SOURCE_DIR}/host/balance/src/protocol.cpp)
target_include_directories(fuzz_balance_parser PRIVATE ${PROJECT_SOURCE_DIR}/host/balance/include)
target_compile_options(fuzz_balance_parser PRIVATE ${GRANULAR_FUZZ_FLAGS} -UNDEBUG)
target_link_options(fuzz_balance_parser PRIVATE ${GRANULAR_FUZZ_FLAGS})
granular_werror(fuzz_balance_parser)

file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/corpus_balance_parser)
add_test(NAME fuzz_balance_parser
         COMMAND fuzz_balance_parser -max_total_time=${GRANULAR_FUZZ_SECONDS} -seed=1
                 -print_final_stats=1 ${CMAKE_CURRENT_BINARY_DIR}/corpus_balance_parser)
set_tests_properties(fuzz_balance_parser PROPERTIES LABELS fuzz TIMEOUT 240)
