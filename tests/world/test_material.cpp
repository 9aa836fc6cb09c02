#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "granular/world/material.hpp"

namespace gw = granular::world;

TEST(Material, AllPresetsLoadAndDiffer) {
  const auto names = gw::material_preset_names();
  ASSERT_GE(names.size(), 4u);
  for (const char* n :
       {"silica_sand_70mesh", "fine_powder_cohesive", "coarse_salt", "light_flakes"}) {
    const auto m = gw::load_material_preset(n);
    EXPECT_EQ(m.name, n);
  }
  const auto sand = gw::default_material();
  EXPECT_NEAR(sand.bulk_density_mg_per_mm3, 1.5, 0.2);
  EXPECT_NEAR(sand.repose_angle_deg, 32.0, 2.0);
  EXPECT_LT(gw::load_material_preset("light_flakes").bulk_density_mg_per_mm3, 0.5);
  EXPECT_GT(gw::load_material_preset("fine_powder_cohesive").repose_angle_deg,
            sand.repose_angle_deg);
  EXPECT_GT(gw::load_material_preset("coarse_salt").grain_mass_mg, sand.grain_mass_mg);
}

TEST(Material, ClearErrorsForBadFiles) {
  EXPECT_THROW(gw::load_material_preset("no_such_material"), std::invalid_argument);
  const std::string path = std::string(GRANULAR_BINARY_DIR) + "/bad_material.yaml";
  {
    std::ofstream f(path);
    f << "name: broken\nbulk_density_mg_per_mm3: 1.5\n";
  }
  try {
    gw::load_material_preset_file(path);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("repose_angle_deg"), std::string::npos) << e.what();
  }
  auto m = gw::default_material();
  m.repose_angle_deg = 80;
  EXPECT_THROW(m.validate(), std::invalid_argument);
  std::remove(path.c_str());
}
