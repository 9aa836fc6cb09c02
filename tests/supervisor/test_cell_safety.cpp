// The cell file's safe-operation keys: robot.speed_scale and the keep_out boxes.
#include <gtest/gtest.h>

#include "granular/common/errors.hpp"
#include "granular/supervisor/cell_config.hpp"

namespace gsv = granular::supervisor;

namespace {

std::string error_of(const std::string& text) {
  try {
    (void)gsv::parse_cell_yaml(text, "c.yaml");
  } catch (const granular::UsageError& e) {
    return e.what();
  }
  return "";
}

/// The built-in cell's text with `robot_line` added to its robot section and `tail` at the end.
std::string cell_with(const std::string& robot_line, const std::string& tail) {
  std::string text = gsv::to_yaml(gsv::builtin_simulated_cell());
  if (!robot_line.empty()) {
    const auto at = text.find("robot:\n") + 7;
    text.insert(at, "  " + robot_line + "\n");
    // the built-in text already has speed_scale: drop the later duplicate
    const auto dup = text.find("  speed_scale: 1\n");
    if (dup != std::string::npos) text.erase(dup, 17);
  }
  return text + tail;
}

}  // namespace

TEST(CellSafety, SpeedScaleDefaultsToOneAndIsReadInRange) {
  EXPECT_DOUBLE_EQ(gsv::builtin_simulated_cell().robot.speed_scale, 1.0);
  const auto c = gsv::parse_cell_yaml(cell_with("speed_scale: 0.25", ""), "c.yaml");
  EXPECT_DOUBLE_EQ(c.robot.speed_scale, 0.25);
  EXPECT_NE(
      error_of(cell_with("speed_scale: 0.05", "")).find("robot.speed_scale must be in 0.1..1"),
      std::string::npos);
  EXPECT_NE(error_of(cell_with("speed_scale: 1.5", "")).find("robot.speed_scale"),
            std::string::npos);
  EXPECT_NE(error_of(cell_with("speed_scale: fast", "")).find("robot.speed_scale must be a number"),
            std::string::npos);
}

TEST(CellSafety, KeepOutBoxesAreReadCheckedAndWrittenBack) {
  const std::string boxes =
      "keep_out:\n"
      "  - name: camera_mast\n    min_mm: [250, 300, 0]\n    max_mm: [350, 400, 800]\n"
      "  - name: wall\n    min_mm: [-600, -600, 0]\n    max_mm: [-500, 600, 900]\n";
  const auto c = gsv::parse_cell_yaml(cell_with("", boxes), "c.yaml");
  ASSERT_EQ(c.keep_out.size(), 2u);
  EXPECT_EQ(c.keep_out[0].name, "camera_mast");
  EXPECT_DOUBLE_EQ(c.keep_out[0].max_mm[1], 400.0);
  EXPECT_DOUBLE_EQ(c.keep_out[1].min_mm[0], -600.0);
  const auto again = gsv::parse_cell_yaml(gsv::to_yaml(c), "again.yaml");
  ASSERT_EQ(again.keep_out.size(), 2u);
  EXPECT_EQ(again.keep_out[1].name, "wall");
  EXPECT_DOUBLE_EQ(again.keep_out[1].max_mm[2], 900.0);
}

TEST(CellSafety, BadKeepOutBoxesNameTheKey) {
  EXPECT_NE(error_of(cell_with("", "keep_out: {name: x}\n")).find("keep_out must be a list"),
            std::string::npos);
  EXPECT_NE(error_of(cell_with("", "keep_out:\n  - name: x\n    min_mm: [0, 0, 0]\n"))
                .find("missing key keep_out[0].max_mm"),
            std::string::npos);
  EXPECT_NE(error_of(cell_with("",
                               "keep_out:\n  - name: x\n    min_mm: [0, 0, 0]\n    max_mm: "
                               "[10, 0, 10]\n"))
                .find("keep_out[0] (x): max_mm must be above min_mm"),
            std::string::npos);
  EXPECT_NE(error_of(cell_with("",
                               "keep_out:\n  - name: x\n    min_mm: [0, 0, 0]\n    max_mm: "
                               "[1, 1, 1]\n    colour: red\n"))
                .find("unknown key keep_out[0].colour"),
            std::string::npos);
  EXPECT_NE(error_of(cell_with("",
                               "keep_out:\n  - {name: x, min_mm: [0, 0, 0], max_mm: [1, 1, 1]}\n"
                               "  - {name: x, min_mm: [0, 0, 0], max_mm: [1, 1, 1]}\n"))
                .find("the name x is used twice"),
            std::string::npos);
}
