# The firmware application's tests. The same sources build two ways:
#   host build:  GoogleTest executables (label unit), against the app + simulated board;
#   cross build: one Cortex-M4F image per file, run under qemu-system-arm (mps2-an386) with
#                semihosting (label firmware-target); fwtest is the framework there.
set(GRANULAR_FIRMWARE_TESTS
  test_filters
  test_stability
  test_settled_estimator
  test_pulse_engine
  test_calibration_store
  test_application
  test_can_node)

if(CMAKE_CROSSCOMPILING)
  foreach(test IN LISTS GRANULAR_FIRMWARE_TESTS)
    # Registered as firmware_target_<test> (firmware/boards/qemu_mps2).
    granular_add_qemu_test(${test} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${test}.cpp)
  endforeach()
else()
  foreach(test IN LISTS GRANULAR_FIRMWARE_TESTS)
    string(REPLACE "test_" "test_firmware_" host_test ${test})
    granular_add_gtest(${host_test} SOURCES ${test}.cpp LIBS granular::firmware_sim LABELS unit)
    target_compile_definitions(${host_test} PRIVATE GRANULAR_FWTEST_GTEST)
    target_include_directories(${host_test} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  endforeach()
endif()
