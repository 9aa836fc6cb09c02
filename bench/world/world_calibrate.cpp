// Prints the world's calibration figures beside the paper's (silica preset by default).
//   world_calibrate [trials] [material-name-or-path]
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "granular/world/calibrate.hpp"

int main(int argc, char** argv) {
  try {
    granular::world::CalibrationOptions o;
    if (argc > 1) o.trials = std::atoi(argv[1]);
    if (argc > 2) o.cell.material = granular::world::load_material_preset(argv[2]);
    std::printf("material: %s\n%s", o.cell.material.name.c_str(),
                granular::world::format_calibration(granular::world::run_calibration(o)).c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "world_calibrate: %s\n", e.what());
    return 2;
  }
}
