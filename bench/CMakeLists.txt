# bench/: Google Benchmark programs (and bench commands) that print the speed figures the
# README quotes. Not run by CTest: speed goals are met here, never asserted in tests.
# granular_add_benchmark(NAME SOURCES a.cpp LIBS x y)
function(granular_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE GRANULAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  granular_warnings(${name})
endfunction()

foreach(component firmware gpr motion egm perception world cell balance)
  add_subdirectory(${component})
endforeach()
