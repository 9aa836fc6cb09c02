# tests/: unit, integration and HIL tests, wired into CTest. May depend on everything.
#
# Labels: one scope per test, `unit` (in-process, one component, under 60 s), `integration`
# (several components or the `granular` binary, in-process), `hil` (the rig across
# processes), `vm` (inside a QEMU VM), `reliability` (faults; may be hil too), plus `slow` for
# anything that runs over a minute, and `realtime` for a test whose result depends on the wall
# clock's pace (the rig's whole dispenses, a count of the EGM robot's 4 ms cycles): CI runs
# those in the foreground, with CPU-bound work beside them at nice 19 (.ci/test). The
# firmware preset adds `firmware-target`, the fuzz preset `fuzz`. `ctest -L unit` runs a
# subset. Test executables are named test_<component>_<subject>.
include(GoogleTest)

# The tests' own code builds at -O1 (after the build type's -O2, so it wins): the product's
# libraries they link keep the build's optimisation, and GoogleTest's assertion macros at -O2
# took a quarter longer to compile for no gain in what a test checks.
add_compile_options(-O1)

# granular_add_gtest(NAME SOURCES a.cpp b.cpp LIBS x y LABELS unit [slow] [TIMEOUT s]
#                    [PROPERTIES name value ...])
# PROPERTIES are further test properties with single values (RUN_SERIAL, RESOURCE_LOCK, ...).
# One GoogleTest executable registered with CTest as one test per test case.
function(granular_add_gtest name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS;PROPERTIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE GRANULAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             GRANULAR_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # Tests always build with assertions on.
  target_compile_options(${name} PRIVATE -UNDEBUG)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  granular_warnings(${name})
  if(NOT ARG_LABELS)
    message(FATAL_ERROR "granular_add_gtest(${name}): LABELS needs a scope (unit, integration, hil, ...)")
  endif()
  if(NOT ARG_TIMEOUT)
    if("unit" IN_LIST ARG_LABELS)
      set(ARG_TIMEOUT 60)
    else()
      set(ARG_TIMEOUT 300)
    endif()
  endif()
  if("unit" IN_LIST ARG_LABELS AND ARG_TIMEOUT GREATER 60)
    message(FATAL_ERROR "granular_add_gtest(${name}): a unit test runs under 60 s; label it integration")
  endif()
  gtest_discover_tests(${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT} ${ARG_PROPERTIES} DISCOVERY_TIMEOUT 60
                       TEST_LIST ${name}_TESTS)
  # The labels are set by a script of our own that CTest runs after the discovered tests'
  # file: gtest_discover_tests flattens a list-valued property into its PROPERTIES pairs,
  # so "LABELS hil unit" would keep only "hil". The same script gives each test a state
  # directory of its own (GRANULAR_STATE_DIR: run logs and the control sockets that say a
  # cell is in use), so tests never meet another granular's cell of the same name: a
  # person's rig on the same machine, or another test's rig dispensing beside it. (By the
  # test's number in its program: a socket's path has at most 107 bytes.)
  set(labels_script ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  file(WRITE ${labels_script}
       "set(index 0)\n"
       "foreach(test IN LISTS ${name}_TESTS)\n"
       "  math(EXPR index \"\${index} + 1\")\n"
       "  set_tests_properties(\"\${test}\" PROPERTIES LABELS \"${ARG_LABELS}\"\n"
       "    ENVIRONMENT \"GRANULAR_STATE_DIR=${PROJECT_BINARY_DIR}/test-state/${name}/\${index}\")\n"
       "endforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels_script})
endfunction()

# The rig's whole dispenses run in real time (label `realtime`): five processes on their own
# clocks, under half of one core together. Beside CPU-bound tests under ctest -j2 on a 2-core
# machine (a QEMU boot of the vm tests, a training fixture) their motions and heartbeats were
# starved in clean-clone CI runs ("EGM: robot feedback stopped for 1000 ms during a motion"),
# so by default each runs alone (RUN_SERIAL). With GRANULAR_RIG_TWO_LANES (what .ci/test
# configures, running these tests in a ctest of their own with nothing CPU-bound beside
# them) they run two at a time instead, in two lanes (RESOURCE_LOCK) of about equal length
# in the last CI run's times: lane A the first-use training (303 s) and the balance
# dispense (140 s), which need no fixture; lane B the others (576 s in all). A rig dispense took about 0.45 of a core once GPR's
# OpenBLAS calls stopped spinning a thread pool beside its real-time loops.
option(GRANULAR_RIG_TWO_LANES "Run the rig's real-time dispenses two at a time (CI)" OFF)
if(GRANULAR_RIG_TWO_LANES)
  set(GRANULAR_RIG_LANE_A RESOURCE_LOCK rig_lane_a)
  set(GRANULAR_RIG_LANE_B RESOURCE_LOCK rig_lane_b)
else()
  set(GRANULAR_RIG_LANE_A RUN_SERIAL TRUE)
  set(GRANULAR_RIG_LANE_B RUN_SERIAL TRUE)
endif()

foreach(component common protocol firmware can endeffector balance gpr motion egm perception world robot_sim
                  balance_sim cell store supervisor adapters hardware cli rig vm eval reliability install
                  server browser)
  add_subdirectory(${component})
endforeach()
