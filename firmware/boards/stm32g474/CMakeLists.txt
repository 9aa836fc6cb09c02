# STM32G474 end-effector board: the real image (register-level drivers, no HAL).
# Outputs granular_endeffector.elf/.bin/.hex, prints a size report after linking, and
# registers the CTest check firmware_image_limits (no heap, flash < 64 KiB, RAM < 16 KiB).
# `cmake --build --preset firmware --target flash` programs a board through OpenOCD with an
# ST-LINK (interface/stlink.cfg, target/stm32g4x.cfg); it cannot run on the CI machines.
add_executable(granular_endeffector src/main.cpp src/startup.cpp src/system.cpp src/drivers.cpp
               src/ads1220.cpp)
target_include_directories(granular_endeffector PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                           ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(granular_endeffector PRIVATE granular::firmware_app)
target_compile_options(granular_endeffector PRIVATE -fno-exceptions -fno-rtti)
granular_werror(granular_endeffector)
set(GRANULAR_STM32_LD ${CMAKE_CURRENT_SOURCE_DIR}/stm32g474.ld)
# No start files and no heap: newlib-nano's libc is searched only for memcpy/memset, libm
# for the few float functions; a reference to malloc/_sbrk would fail to link.
target_link_options(granular_endeffector PRIVATE -T${GRANULAR_STM32_LD} -nostartfiles
                    --specs=nano.specs -Wl,--no-warn-rwx-segments
                    -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/granular_endeffector.map)
target_link_libraries(granular_endeffector PRIVATE m)
set_target_properties(granular_endeffector PROPERTIES SUFFIX .elf LINK_DEPENDS ${GRANULAR_STM32_LD})
set(elf $<TARGET_FILE:granular_endeffector>)
add_custom_command(TARGET granular_endeffector POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary ${elf} ${CMAKE_CURRENT_BINARY_DIR}/granular_endeffector.bin
  COMMAND ${CMAKE_OBJCOPY} -O ihex ${elf} ${CMAKE_CURRENT_BINARY_DIR}/granular_endeffector.hex
  COMMAND ${CMAKE_SIZE} ${elf}
  COMMAND ${CMAKE_COMMAND} -DELF=${elf} -DNM=arm-none-eabi-nm -DSIZE=${CMAKE_SIZE}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_image.cmake
  COMMENT "STM32G474 image: .bin, .hex and size report")
add_test(NAME firmware_image_limits
         COMMAND ${CMAKE_COMMAND} -DELF=${elf} -DNM=arm-none-eabi-nm -DSIZE=${CMAKE_SIZE}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_image.cmake)
set_tests_properties(firmware_image_limits PROPERTIES LABELS firmware-target)
find_program(GRANULAR_OPENOCD openocd)
add_custom_target(flash
  COMMAND ${GRANULAR_OPENOCD} -f interface/stlink.cfg -f target/stm32g4x.cfg
          -c "program ${elf} verify reset exit"
  DEPENDS granular_endeffector USES_TERMINAL
  COMMENT "Programming the end-effector board through OpenOCD (ST-LINK)")
