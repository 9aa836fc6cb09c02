# host/supervisor: the dispensing method (assessment, pile building, scooping, adjustment,
# transfer, time accounting, strategies, active learning), the cell file, and the CLI
# commands `granular dispense | status | train | store`.
add_library(granular_supervisor STATIC
  src/cell_config.cpp src/expected_time.cpp src/fine_tuner.cpp src/phase_timer.cpp
  src/strategy.cpp src/supervisor.cpp src/result_json.cpp src/trainer.cpp src/commands.cpp src/board_scale.cpp src/gpr_models.cpp src/egm_robot.cpp src/camera_perception.cpp)
add_library(granular::supervisor ALIAS granular_supervisor)
target_include_directories(granular_supervisor PUBLIC include)
target_compile_features(granular_supervisor PUBLIC cxx_std_20)
target_link_libraries(granular_supervisor PUBLIC granular::common granular::store granular::endeffector granular::gpr granular::motion granular::egm granular::perception CLI11::CLI11
  PRIVATE yaml-cpp fmt::fmt nlohmann_json::nlohmann_json)
granular_warnings(granular_supervisor)
