// `granular cell check` offline planning and `granular teach`'s file editing.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "common/scratch.hpp"
#include "granular/adapters/cell_check.hpp"
#include "granular/adapters/egm_robot.hpp"
#include "granular/adapters/teach.hpp"
#include "granular/common/errors.hpp"

namespace ga = granular::adapters;
namespace gsv = granular::supervisor;

namespace {

int problems(const std::vector<ga::CellCheckLine>& lines, const std::string& key_part) {
  int n = 0;
  for (const auto& l : lines)
    if (!l.ok && l.key.find(key_part) != std::string::npos) ++n;
  return n;
}

std::string dump(const std::vector<ga::CellCheckLine>& lines) {
  std::string s;
  for (const auto& l : lines)
    s += (l.ok ? "ok " : "PROBLEM ") + l.motion + ": " + l.detail + " [" + l.key + "]\n";
  return s;
}

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

TEST(CellCheck, TheDefaultCellPlansEveryPrimitive) {
  const auto lines = ga::check_cell(gsv::builtin_simulated_cell());
  EXPECT_EQ(problems(lines, ""), 0) << dump(lines);
  EXPECT_GE(lines.size(), 20u) << dump(lines);  // home, 8 scoops, 8 strokes, pours, ...
}

TEST(CellCheck, ATargetOutOfReachNamesTheTargetKey) {
  gsv::CellConfig c = gsv::builtin_simulated_cell();
  c.target.floor_centre_in_base_mm = {900.0, 300.0, 100.0};
  const auto lines = ga::check_cell(c);
  EXPECT_GE(problems(lines, "target.floor_centre_in_base_mm"), 1) << dump(lines);
  EXPECT_EQ(problems(lines, "source."), 0) << dump(lines);
}

TEST(CellCheck, AKeepOutBoxOnTheTransferNamesTheBox) {
  gsv::CellConfig c = gsv::builtin_simulated_cell();
  const auto& t = c.target.floor_centre_in_base_mm;
  c.keep_out.push_back({"lamp", {t[0] - 50, t[1] - 50, t[2]}, {t[0] + 50, t[1] + 50, t[2] + 300}});
  const auto lines = ga::check_cell(c);
  EXPECT_GE(problems(lines, "keep_out[0] (lamp)"), 1) << dump(lines);
}

TEST(Teach, AContainerIsWrittenWhereItStandsAndTheRestOfTheFileIsKept) {
  const gsv::CellConfig builtin = gsv::builtin_simulated_cell();
  std::string text = gsv::to_yaml(builtin);
  text.insert(0, "# my lab cell: keep this comment\n");
  const auto home = ga::primitives_for(builtin).home_joints();
  const Eigen::Vector3d p = ga::scoop_origin_in_base(builtin, home);
  // Home is the scoop level 80 mm above the source's floor centre.
  EXPECT_NEAR(p.x(), 400.0, 0.5);
  EXPECT_NEAR(p.z(), 180.0, 0.5);
  const ga::TaughtValue t = ga::teach(text, "c.yaml", ga::TeachPoint::target, home);
  EXPECT_EQ(t.key, "target.floor_centre_in_base_mm");
  EXPECT_EQ(t.text.rfind("# my lab cell: keep this comment\n", 0), 0u);
  const gsv::CellConfig taught = gsv::parse_cell_yaml(t.text, "c.yaml");
  EXPECT_NEAR(taught.target.floor_centre_in_base_mm[0], p.x(), 0.06);
  EXPECT_NEAR(taught.target.floor_centre_in_base_mm[2], p.z(), 0.06);
  EXPECT_EQ(taught.source.floor_centre_in_base_mm, builtin.source.floor_centre_in_base_mm);
  // Home: the height above the source.
  const ga::TaughtValue h = ga::teach(text, "c.yaml", ga::TeachPoint::home, home);
  EXPECT_EQ(h.key, "robot.home_height_mm");
  const gsv::CellConfig with_home = gsv::parse_cell_yaml(h.text, "c.yaml");
  ASSERT_TRUE(with_home.robot.home_height_mm.has_value());
  EXPECT_NEAR(*with_home.robot.home_height_mm, 80.0, 0.1);
  // Taught again: replaced in place, not added twice.
  const ga::TaughtValue h2 = ga::teach(h.text, "c.yaml", ga::TeachPoint::home, home);
  EXPECT_EQ(h2.text, h.text);
}

TEST(Teach, BadInputIsRefusedByName) {
  const gsv::CellConfig builtin = gsv::builtin_simulated_cell();
  const std::string text = gsv::to_yaml(builtin);
  const granular::motion::JointsDeg turned_away{70, 0, 0, 0, 60, 0};  // far from the source
  try {
    (void)ga::teach(text, "c.yaml", ga::TeachPoint::home, turned_away);
    FAIL();
  } catch (const granular::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("home must be above the source"), std::string::npos)
        << e.what();
  }
  std::string block = text;
  const std::string flow = "floor_centre_in_base_mm: [300, 220, 100]";
  const auto at = block.find(flow);
  ASSERT_NE(at, std::string::npos) << block;
  block.replace(at, flow.size(), "floor_centre_in_base_mm:\n    - 300\n    - 220\n    - 100");
  ASSERT_NO_THROW((void)gsv::parse_cell_yaml(block, "block.yaml"));
  try {
    (void)ga::teach(block, "block.yaml", ga::TeachPoint::target, turned_away);
    FAIL();
  } catch (const granular::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("must be written as [x, y, z]"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)ga::teach_point_from_string("tool"), granular::UsageError);
}

TEST(Teach, TheFileIsReplacedAtomicallyAndTheOldOneKept) {
  const auto path = granular::testing::scratch_file("cell.yaml");
  std::ofstream(path) << "old text\n";
  ga::write_cell_file_atomically(path, "new text\n");
  EXPECT_EQ(read(path), "new text\n");
  EXPECT_EQ(read(path.string() + ".bak"), "old text\n");
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".tmp"));
  EXPECT_THROW(ga::write_cell_file_atomically("/nonexistent-dir/cell.yaml", "x"),
               granular::UsageError);
}
