# firmware/: the end-effector board's program. May depend on shared/ only.
#   app/            the application (scale pipeline, pulse engine, CAN node, failsafe),
#                   written against small hardware interfaces; built in both builds
#   boards/sim      the simulated board (Linux), host build only
#   boards/stm32g474, boards/qemu_mps2   cross build only
add_subdirectory(app)
if(CMAKE_CROSSCOMPILING)
  enable_testing()  # the top level enables it only after this folder; the QEMU tests are here
  add_subdirectory(boards/stm32g474)
  add_subdirectory(boards/qemu_mps2)
  # The application's tests for the target (QEMU): the same sources as the host's tests.
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/firmware ${CMAKE_CURRENT_BINARY_DIR}/target_tests)
else()
  add_subdirectory(boards/sim)
endif()
