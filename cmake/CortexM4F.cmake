# CPU flags for the Cortex-M4F (STM32G474, QEMU mps2-an386): the one place they live.
set(GRANULAR_CPU_FLAGS -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16)
# Freestanding C++ for the MCU: no exceptions, no RTTI, no thread-safe statics.
set(GRANULAR_FIRMWARE_CXX_FLAGS -fno-exceptions -fno-rtti -fno-threadsafe-statics
    -fno-use-cxa-atexit -ffunction-sections -fdata-sections)
add_compile_options(${GRANULAR_CPU_FLAGS}
                    "$<$<COMPILE_LANGUAGE:CXX>:${GRANULAR_FIRMWARE_CXX_FLAGS}>"
                    "$<$<COMPILE_LANGUAGE:C>:-ffunction-sections;-fdata-sections>")
add_link_options(${GRANULAR_CPU_FLAGS} -Wl,--gc-sections)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
