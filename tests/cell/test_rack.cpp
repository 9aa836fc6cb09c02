// The simulated cell with a rack (host/supervisor/cells/simulated-rack.yaml): each target
// position is a container of its own in the world, and a transfer after select_target(k)
// lands in container k only.
#include <gtest/gtest.h>

#include <vector>

#include "granular/cell/simulated_cell.hpp"
#include "granular/common/errors.hpp"
#include "granular/supervisor/cell_config.hpp"

namespace gsv = granular::supervisor;

TEST(CellRack, EachPositionIsItsOwnContainerAndTransfersLandInTheSelectedOne) {
  const gsv::CellConfig config = gsv::load_cell_file(std::string(GRANULAR_SOURCE_DIR) +
                                                     "/host/supervisor/cells/simulated-rack.yaml");
  ASSERT_EQ(config.target_count(), 20);
  gsv::SimulatedCellOptions options;
  options.container_mg = 6000;
  granular::cell::SimulatedCell cell(config, options);
  EXPECT_EQ(cell.target_positions(), 20);
  EXPECT_THROW(cell.select_target(20), granular::UsageError);
  gsv::CellPorts ports = cell.ports();
  for (int k = 0; k < 20; ++k) {
    std::vector<double> before;
    for (int i = 0; i < 20; ++i) before.push_back(cell.world().mass_in_target_at_mg(i));
    const gsv::SceneAssessment view = ports.perception->assess(ports.scale->settled_mass_mg());
    ports.robot->scoop(view.scoop_path, gsv::ScoopDive::capture);
    const double carried = cell.world().mass_in_scoop_mg();
    ASSERT_GT(carried, 0.5);
    cell.select_target(k);
    ports.robot->transfer_to_target();
    for (int i = 0; i < 20; ++i) {
      const double gained =
          cell.world().mass_in_target_at_mg(i) - before[static_cast<std::size_t>(i)];
      if (i == k)
        EXPECT_GT(gained, 0.9 * carried) << "position " << k;
      else
        EXPECT_EQ(gained, 0.0) << "position " << i << " while transferring to " << k;
    }
  }
  EXPECT_NEAR(
      cell.world().mass_in_target_mg(),
      [&] {
        double sum = 0;
        for (int i = 0; i < 20; ++i) sum += cell.world().mass_in_target_at_mg(i);
        return sum;
      }(),
      1e-9);
}

TEST(CellRack, TheCellFileRackIsValidatedAndRoundTrips) {
  gsv::CellConfig c = gsv::builtin_simulated_cell();
  c.target_positions_mm = {{250, 220, 100}, {350, 220, 100}};
  const gsv::CellConfig back = gsv::parse_cell_yaml(gsv::to_yaml(c), "rack.yaml");
  EXPECT_EQ(back.target_count(), 3);
  EXPECT_EQ(back.target_at(2).floor_centre_in_base_mm[0], 350.0);
  EXPECT_EQ(back.target_at(2).inner_diameter_mm, c.target.inner_diameter_mm);
  const std::string good = gsv::to_yaml(gsv::builtin_simulated_cell());
  try {
    (void)gsv::parse_cell_yaml(good + "target_positions_mm:\n  - [1, 2, 3]\n  - [1, 2]\n",
                               "bad.yaml");
    FAIL() << "a rack entry of two numbers was accepted";
  } catch (const granular::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("target_positions_mm[1]"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)gsv::parse_cell_yaml(good + "target_positions_mm: 5\n", "bad.yaml"),
               granular::UsageError);
}
