# granular: robotic dispensing of granular material (see README.md).
#
# Two kinds of build from this one tree:
#   - host (default): everything that runs on Linux: the `granular` program, the host
#     libraries, the simulated board, the HIL rig and the tests.
#   - firmware: a cross build for the end-effector board (Cortex-M4F) with
#     toolchain/arm-none-eabi.cmake: only shared/ and firmware/ are built.
cmake_minimum_required(VERSION 3.25)
project(granular VERSION 0.1.0 DESCRIPTION "Robotic dispensing of granular material on demand"
        LANGUAGES C CXX ASM)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GranularWarnings)
add_subdirectory(toolchain)

set(GRANULAR_PRODUCT_VERSION "${PROJECT_VERSION}")

if(CMAKE_CROSSCOMPILING)
  # Firmware build: freestanding C++ only.
  include(CortexM4F)
  add_subdirectory(shared)
  add_subdirectory(firmware)
  enable_testing()
  return()
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(GRANULAR_FUZZ_ONLY "Build only the libFuzzer targets (clang)" OFF)
if(GRANULAR_FUZZ_ONLY)
  enable_testing()
  add_subdirectory(shared)
  add_subdirectory(tests/fuzz)
  return()
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(GRANULAR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(GRANULAR_SANITIZE)
  # -fno-sanitize=vptr: the firmware application and the simulated board are built without
  # RTTI (freestanding rules), and UBSan's vptr check needs RTTI on both sides; it reported
  # SimulatedBoard::Pwm "invalid vptr" when hil/cell (with RTTI) read the board's PWM.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Host dependencies, all from Debian packages (see .ci/install-deps).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED CONFIG PATHS /usr/lib/x86_64-linux-gnu/cmake/nlopt_cxx)
find_package(Protobuf REQUIRED)
find_package(GranularOpenCV REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)

enable_testing()

add_subdirectory(shared)
add_subdirectory(firmware)
add_subdirectory(host)
add_subdirectory(hil)
add_subdirectory(tests)
add_subdirectory(bench)

include(GranularInstall)
