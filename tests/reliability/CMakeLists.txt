# The reliability suite (CTest label `reliability`): faults on the links and the process,
# bad input everywhere. Each test runs well under a minute.
if(TARGET granular::firmware_sim)
  granular_add_gtest(test_reliability_can
    SOURCES test_can_faults.cpp
    LIBS granular::endeffector granular::can granular::firmware_sim
    LABELS reliability TIMEOUT 120)
endif()

granular_add_gtest(test_reliability_egm
  SOURCES test_egm_faults.cpp
  LIBS granular::egm granular::robot_sim granular::motion
  LABELS reliability TIMEOUT 120)

if(TARGET granular::firmware_sim)
  granular_add_gtest(test_reliability_bad_input
    SOURCES test_bad_input.cpp
    LIBS granular::endeffector granular::can granular::firmware_sim fmt::fmt
    LABELS reliability TIMEOUT 120)
  add_dependencies(test_reliability_bad_input granular)
endif()

# kill -9 of the `granular` binary mid-dispense, then recovery on the in-process cell.
if(TARGET granular::cell)
  granular_add_gtest(test_reliability_crash
    SOURCES test_crash_recovery.cpp
    LIBS granular::cell granular::supervisor granular::store fmt::fmt
    LABELS reliability TIMEOUT 120)
  add_dependencies(test_reliability_crash granular)
endif()
