# tests/: unit, integration and HIL tests, wired into CTest. May depend on everything.
#
# Labels: unit, firmware-target, hil, vm, slow, reliability, fuzz. `ctest -L unit` runs a subset.
include(GoogleTest)

# granular_add_gtest(NAME SOURCES a.cpp b.cpp LIBS x y LABELS unit [TIMEOUT s])
# One GoogleTest executable registered with CTest as one test per test case.
function(granular_add_gtest name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE GRANULAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             GRANULAR_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # Tests always build with assertions on.
  target_compile_options(${name} PRIVATE -UNDEBUG)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  granular_warnings(${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  gtest_discover_tests(${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT} DISCOVERY_TIMEOUT 60
                       TEST_LIST ${name}_TESTS)
  # The labels are set by a script of our own that CTest runs after the discovered tests'
  # file: gtest_discover_tests flattens a list-valued property into its PROPERTIES pairs,
  # so "LABELS hil unit" would keep only "hil".
  set(labels_script ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  file(WRITE ${labels_script}
       "foreach(test IN LISTS ${name}_TESTS)\n"
       "  set_tests_properties(\"\${test}\" PROPERTIES LABELS \"${ARG_LABELS}\")\n"
       "endforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels_script})
endfunction()

set(GRANULAR_TEST_COMPONENTS common protocol firmware can endeffector gpr motion egm perception
    world robot_sim cell store supervisor rig vm cli eval reliability)
foreach(component IN LISTS GRANULAR_TEST_COMPONENTS)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/CMakeLists.txt)
    add_subdirectory(${component})
  endif()
endforeach()
