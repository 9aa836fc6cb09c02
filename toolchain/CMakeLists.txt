# toolchain/: nothing to build. The toolchain file is used through the `firmware` preset
# (CMAKE_TOOLCHAIN_FILE); flashing configuration for OpenOCD lives beside it.
set(GRANULAR_TOOLCHAIN_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "toolchain/ folder")
