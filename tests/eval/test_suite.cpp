// Suites: the paper's Table 3, CSV parsing with errors naming line and column, random suites.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "granular/common/errors.hpp"
#include "granular/eval/seed_streams.hpp"
#include "granular/eval/suite.hpp"

using granular::UsageError;
using namespace granular::eval;

namespace {

std::string message_of(const std::string& text) {
  try {
    (void)parse_suite_csv(text, "s.csv");
  } catch (const UsageError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(Suite, PaperSuiteIsTable3OfThePaper) {
  const auto suite = paper_suite();
  ASSERT_EQ(suite.size(), 10u);
  std::ifstream file(GRANULAR_SOURCE_DIR "/docs/reference/data/paper_table3_dispense.csv");
  ASSERT_TRUE(file) << "docs/reference/data/paper_table3_dispense.csv not found";
  std::stringstream text;
  text << file.rdbuf();
  // The table has no seed column: add one so the parser can read it as a suite.
  std::string csv, line;
  std::istringstream in(text.str());
  bool header = true;
  int i = 0;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    csv += line + (header ? ",seed\n" : "," + std::to_string(++i) + "\n");
    header = false;
  }
  const auto from_file = parse_suite_csv(csv, "table3");
  ASSERT_EQ(from_file.size(), suite.size());
  for (std::size_t k = 0; k < suite.size(); ++k) {
    EXPECT_DOUBLE_EQ(suite[k].target_mg, from_file[k].target_mg) << k;
    EXPECT_DOUBLE_EQ(suite[k].container_mg, from_file[k].container_mg) << k;
    EXPECT_EQ(suite[k].seed, world_seed(SeedStream::paper, 1, k + 1));
    EXPECT_EQ(suite[k].index, static_cast<int>(k) + 1);
  }
  double sum = 0;
  for (const auto& r : paper_results()) sum += r.t_o_s;
  EXPECT_NEAR(sum / 10.0, 60.4, 1e-9);  // the paper's mean t_o
}

TEST(Suite, ParsesColumnsInAnyOrderWithCommentsAndExtraColumns) {
  const auto s = parse_suite_csv(
      "# a suite\nseed,note,container_mg,target_mg\n\n7,x,1500,42.5\n 8 , y , 2000 , 60\n",
      "s.csv");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_DOUBLE_EQ(s[0].target_mg, 42.5);
  EXPECT_DOUBLE_EQ(s[0].container_mg, 1500);
  EXPECT_EQ(s[0].seed, 7u);
  EXPECT_EQ(s[1].index, 2);
  EXPECT_DOUBLE_EQ(s[1].target_mg, 60);
  EXPECT_EQ(parse_suite_csv(to_csv(s), "round trip").size(), 2u);
}

TEST(Suite, ErrorsNameTheFileLineAndColumn) {
  EXPECT_NE(message_of("target_mg,seed\n50,1\n").find("no column 'container_mg'"),
            std::string::npos);
  const std::string bad_number = message_of("target_mg,container_mg,seed\n50,2000,1\n60,abc,2\n");
  EXPECT_NE(bad_number.find("s.csv line 3 column 2 (container_mg)"), std::string::npos)
      << bad_number;
  EXPECT_NE(bad_number.find("'abc' is not a number"), std::string::npos) << bad_number;
  EXPECT_NE(message_of("target_mg,container_mg,seed\n-5,2000,1\n")
                .find("line 2 column 1 (target_mg): -5 must be > 0"),
            std::string::npos);
  EXPECT_NE(message_of("target_mg,container_mg,seed\n5,inf,1\n").find("not finite"),
            std::string::npos);
  EXPECT_NE(message_of("target_mg,container_mg,seed\n5,2000,1.5\n")
                .find("column 3 (seed): '1.5' is not a non-negative integer"),
            std::string::npos);
  EXPECT_NE(message_of("target_mg,container_mg,seed\n5,2000,-1\n").find("seed"), std::string::npos);
  EXPECT_NE(message_of("target_mg,container_mg,seed\n5,2000\n")
                .find("line 2: 2 fields, the header has 3; column 3 (seed) is missing"),
            std::string::npos);
  EXPECT_NE(message_of("target_mg,container_mg,seed\n").find("no request"), std::string::npos);
  EXPECT_NE(message_of("").find("empty"), std::string::npos);
}

TEST(Suite, LoadSuiteSpecs) {
  EXPECT_EQ(load_suite("paper").size(), 10u);
  const auto r = load_suite("random:50:3");
  ASSERT_EQ(r.size(), 50u);
  EXPECT_EQ(load_suite("random:50:3")[17].target_mg, r[17].target_mg);  // reproducible
  EXPECT_NE(load_suite("random:50:4")[17].target_mg, r[17].target_mg);
  int regular = 0;
  for (const auto& q : r) {
    EXPECT_GE(q.target_mg, 20.0);
    EXPECT_LE(q.target_mg, 200.0);
    EXPECT_GE(q.container_mg, 1000.0);
    EXPECT_LE(q.container_mg, 3500.0);
    regular += q.container_mg >= 3000.0;
  }
  EXPECT_GE(regular, 10);
  EXPECT_THROW((void)load_suite("random:0"), UsageError);
  EXPECT_THROW((void)load_suite("random:x"), UsageError);
  EXPECT_THROW((void)load_suite("random:5:-1"), UsageError);
  try {
    (void)load_suite("/nonexistent/suite.csv");
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/suite.csv: cannot read"), std::string::npos);
  }
}
