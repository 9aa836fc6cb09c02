# host/motion: IRB120 kinematics, trajectories, motion primitives (with DMPs learned from
# demonstration), `granular robot` commands.
add_library(granular_motion STATIC src/irb120.cpp src/trajectory.cpp src/dmp.cpp src/settings.cpp
            src/primitives.cpp src/cli.cpp)
add_library(granular::motion ALIAS granular_motion)
target_include_directories(granular_motion PUBLIC include)
target_link_libraries(granular_motion PUBLIC granular::common Eigen3::Eigen PRIVATE fmt::fmt yaml-cpp CLI11::CLI11
                      nlohmann_json::nlohmann_json)
granular_warnings(granular_motion)
