# The simulated board (Linux): the application against simulated hardware, plus the
# stand-in pan model. Depends on shared/ and the application only (no host code).
add_library(granular_firmware_sim STATIC src/simulated_board.cpp src/pan_model.cpp)
add_library(granular::firmware_sim ALIAS granular_firmware_sim)
target_include_directories(granular_firmware_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_firmware_sim PUBLIC granular::firmware_app)
target_compile_options(granular_firmware_sim PRIVATE -fno-exceptions -fno-rtti)
granular_werror(granular_firmware_sim)
