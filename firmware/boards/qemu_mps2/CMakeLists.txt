# QEMU mps2-an386 (Cortex-M4F) board: runs the firmware's tests on the real instruction set
# under qemu-system-arm with semihosting (see docs/reference/platform.md).
find_program(GRANULAR_QEMU_ARM qemu-system-arm REQUIRED)
add_library(granular_qemu_startup OBJECT startup.cpp)
target_compile_options(granular_qemu_startup PRIVATE -O2)
set(GRANULAR_QEMU_LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an386.ld CACHE INTERNAL "")

# The simulated board and stand-in pan, compiled for the target so the same tests run here.
set(GRANULAR_SIM_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../sim)
add_library(granular_firmware_sim_target STATIC ${GRANULAR_SIM_DIR}/src/simulated_board.cpp
                                                ${GRANULAR_SIM_DIR}/src/pan_model.cpp)
target_include_directories(granular_firmware_sim_target PUBLIC ${GRANULAR_SIM_DIR}/include)
target_link_libraries(granular_firmware_sim_target PUBLIC granular::firmware_app)
granular_werror(granular_firmware_sim_target)

# granular_add_qemu_test(NAME SOURCES a.cpp ...): one image per test file, run by CTest
# under QEMU (label firmware-target). QEMU's exit code is the number of failed tests.
function(granular_add_qemu_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES} ${PROJECT_SOURCE_DIR}/tests/firmware/fwtest/fwtest_main.cpp
                 $<TARGET_OBJECTS:granular_qemu_startup>)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/firmware)
  target_link_libraries(${name} PRIVATE granular_firmware_sim_target granular::firmware_app m)
  target_link_options(${name} PRIVATE -T${GRANULAR_QEMU_LINKER_SCRIPT} --specs=rdimon.specs
                      -nostartfiles -Wl,--no-warn-rwx-segments)
  set_target_properties(${name} PROPERTIES SUFFIX .elf)
  granular_warnings(${name})
  add_test(NAME firmware_target_${name}
           COMMAND ${GRANULAR_QEMU_ARM} -M mps2-an386 -nographic -monitor none
                   -semihosting-config enable=on,target=native -kernel $<TARGET_FILE:${name}>)
  set_tests_properties(firmware_target_${name} PROPERTIES LABELS firmware-target TIMEOUT 240
                       FAIL_REGULAR_EXPRESSION "FAILED")
endfunction()

# The pipeline's instruction count per ADC sample (a benchmark, not a test).
add_executable(bench_pipeline_target bench_pipeline_target.cpp $<TARGET_OBJECTS:granular_qemu_startup>)
target_link_libraries(bench_pipeline_target PRIVATE granular_firmware_sim_target granular::firmware_app m)
target_link_options(bench_pipeline_target PRIVATE -T${GRANULAR_QEMU_LINKER_SCRIPT} --specs=rdimon.specs
                    -nostartfiles -Wl,--no-warn-rwx-segments)
set_target_properties(bench_pipeline_target PROPERTIES SUFFIX .elf)
add_custom_target(bench_pipeline_target_run
  COMMAND ${GRANULAR_QEMU_ARM} -M mps2-an386 -nographic -monitor none -icount shift=0
          -semihosting-config enable=on,target=native -kernel $<TARGET_FILE:bench_pipeline_target>
  DEPENDS bench_pipeline_target USES_TERMINAL)
