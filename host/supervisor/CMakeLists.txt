# host/supervisor: the dispensing method (assessment, pile building, scooping, adjustment,
# transfer, time accounting, strategies, active learning) and the cell file. It reaches the
# cell only through its ports (ports.hpp, session.hpp): it links common and store, nothing
# else of host/ (yaml-cpp parses the cell file, fmt formats messages, nlohmann-json writes a
# result as JSON; all private).
add_library(granular_supervisor STATIC
  src/cell_config.cpp
  src/expected_time.cpp
  src/fine_tuner.cpp
  src/phase_timer.cpp
  src/result_json.cpp
  src/result_record.cpp
  src/session.cpp
  src/scoop_geometry.cpp
  src/strategy.cpp
  src/supervisor.cpp
  src/trainer.cpp)
add_library(granular::supervisor ALIAS granular_supervisor)
target_include_directories(granular_supervisor PUBLIC include)
target_compile_features(granular_supervisor PUBLIC cxx_std_20)
target_link_libraries(granular_supervisor PUBLIC granular::common granular::store
  PRIVATE yaml-cpp fmt::fmt nlohmann_json::nlohmann_json)
granular_warnings(granular_supervisor)
