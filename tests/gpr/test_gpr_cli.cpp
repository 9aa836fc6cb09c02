// `granular model fit|predict|invert|check` end to end through the program.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "synthetic.hpp"

namespace {

namespace fs = std::filesystem;

struct CliResult {
  int exit_code;
  std::string out;
};

CliResult run(const std::string& args) {
  const std::string cmd = std::string(GRANULAR_BINARY_DIR) + "/bin/granular " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) out += buf.data();
  const int status = pclose(p);
  return {WEXITSTATUS(status), out};
}

class ModelCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("gpr_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    std::ofstream csv(dir_ / "scoop.csv");
    csv << "container_mg,extra,score,scooped_mg\n";
    for (const auto& t : granular::gpr::testing::scoop_trials(20, 2, 3, false)) {
      csv << t.inputs[1] << ",z," << t.inputs[0] << "," << t.outcome_mg << "\n";
    }
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(ModelCli, FitPredictInvertCheck) {
  CliResult fit = run("model fit --kind scoop --data " + path("scoop.csv") + " --out " +
                      path("m.json") + " --kernel matern52 --mean sigmoid");
  ASSERT_EQ(fit.exit_code, 0) << fit.out;
  ASSERT_TRUE(fs::exists(path("m.json")));
  CliResult pred =
      run("model predict --model " + path("m.json") + " --at score=4.5,container_mg=2000 --json");
  ASSERT_EQ(pred.exit_code, 0) << pred.out;
  const auto p = nlohmann::json::parse(pred.out);
  EXPECT_GT(p["mean_mg"].get<double>(), 0.0);
  EXPECT_GT(p["std_mg"].get<double>(), 0.0);
  CliResult text =
      run("model predict --model " + path("m.json") + " --at score=4.5,container_mg=2000");
  EXPECT_NE(text.out.find("mean_mg: "), std::string::npos);
  EXPECT_NE(text.out.find("std_mg: "), std::string::npos);

  CliResult inv =
      run("model invert --model " + path("m.json") + " --target 60 --fix container_mg=2000 --json");
  ASSERT_EQ(inv.exit_code, 0) << inv.out;
  const auto i = nlohmann::json::parse(inv.out);
  ASSERT_TRUE(i["reachable"].get<bool>()) << inv.out;
  EXPECT_LE(std::abs(i["residual_mg"].get<double>()), 0.01);
  for (const char* key : {"score", "container_mg", "mean_mg", "std_mg", "residual_mg"})
    EXPECT_TRUE(i.contains(key)) << key;
  CliResult far = run("model invert --model " + path("m.json") +
                      " --target 5000 --fix container_mg=2000 --bounds score=2:5");
  ASSERT_EQ(far.exit_code, 0) << far.out;
  EXPECT_NE(far.out.find("reachable: no"), std::string::npos) << far.out;
  EXPECT_NE(far.out.find("closest_reachable_mg"), std::string::npos) << far.out;

  CliResult check =
      run("model check --model " + path("m.json") + " --data " + path("scoop.csv") + " --json");
  ASSERT_EQ(check.exit_code, 0) << check.out;
  const auto c = nlohmann::json::parse(check.out);
  EXPECT_LT(c["rmse_mg"].get<double>(), 5.0);
  EXPECT_GT(c["coverage_95"].get<double>(), 0.8);
  EXPECT_TRUE(c.contains("msll"));
}

TEST_F(ModelCli, FitTransferredFromOtherModelFilesRecordsItsSources) {
  // Two "other materials" (the same trials, scaled as by density), then a fit of the few
  // trials of scoop.csv with their prior; fit and check name the sources.
  for (const auto& [name, factor] : {std::pair{"sand", 1.5}, {"flakes", 0.6}}) {
    std::ofstream csv(dir_ / (std::string(name) + ".csv"));
    csv << "score,container_mg,scooped_mg\n";
    for (const auto& t : granular::gpr::testing::scoop_trials(40, 1, 8, false))
      csv << t.inputs[0] << "," << t.inputs[1] << "," << factor * t.outcome_mg << "\n";
    csv.close();
    const CliResult f = run("model fit --kind scoop --data " + path(std::string(name) + ".csv") +
                            " --out " + path(std::string(name) + ".json") + " --restarts 2");
    ASSERT_EQ(f.exit_code, 0) << f.out;
  }
  const CliResult fit =
      run("model fit --kind scoop --data " + path("scoop.csv") + " --out " + path("new.json") +
          " --transfer-from " + path("sand.json") + "," + path("flakes.json"));
  ASSERT_EQ(fit.exit_code, 0) << fit.out;
  EXPECT_NE(fit.out.find("transferred_from: sand (40 trials), flakes (40 trials)"),
            std::string::npos)
      << fit.out;
  const CliResult check =
      run("model check --model " + path("new.json") + " --data " + path("scoop.csv") + " --json");
  ASSERT_EQ(check.exit_code, 0) << check.out;
  const auto j = nlohmann::json::parse(check.out);
  ASSERT_EQ(j["transferred_from"].size(), 2U) << check.out;
  EXPECT_EQ(j["transferred_from"][0]["name"], "sand");
  EXPECT_EQ(j["transferred_from"][1]["trials"], 40);
  const CliResult plain =
      run("model check --model " + path("sand.json") + " --data " + path("scoop.csv"));
  ASSERT_EQ(plain.exit_code, 0) << plain.out;
  EXPECT_EQ(plain.out.find("transferred_from"), std::string::npos) << plain.out;
  // A pour model is not a source of a scoop model.
  const CliResult wrong = run("model fit --kind pour --data " + path("scoop.csv") + " --out " +
                              path("x.json") + " --transfer-from " + path("sand.json"));
  EXPECT_EQ(wrong.exit_code, 2) << wrong.out;
}

TEST_F(ModelCli, BadInputExitsTwoAndNamesTheProblem) {
  std::ofstream(path("nocol.csv")) << "score,scooped_mg\n1,2\n";
  CliResult r =
      run("model fit --kind scoop --data " + path("nocol.csv") + " --out " + path("m.json"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("missing column 'container_mg'"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(path("m.json")));

  std::ofstream(path("badnum.csv")) << "score,container_mg,scooped_mg\n1,2,3\n4,five,6\n";
  r = run("model fit --kind scoop --data " + path("badnum.csv") + " --out " + path("m.json"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("line 3"), std::string::npos) << r.out;

  ASSERT_EQ(run("model fit --kind scoop --data " + path("scoop.csv") + " --out " + path("m.json"))
                .exit_code,
            0);
  r = run("model predict --model " + path("m.json") + " --at score=4.5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("container_mg"), std::string::npos) << r.out;
  r = run("model invert --model " + path("m.json") + " --target 50 --fix weight=3");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("weight"), std::string::npos) << r.out;
  r = run("model fit --kind sweep --data " + path("scoop.csv") + " --out " + path("x.json"));
  EXPECT_EQ(r.exit_code, 2);

  // A model file of another version is refused, naming the version.
  auto j = nlohmann::json::parse(std::ifstream(path("m.json")));
  j["version"] = 99;
  std::ofstream(path("v99.json")) << j.dump();
  r = run("model predict --model " + path("v99.json") + " --at score=4.5,container_mg=2000");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("version 99"), std::string::npos) << r.out;

  // Nothing half-written: a failed fit leaves an existing model file untouched.
  const auto before = fs::file_size(path("m.json"));
  r = run("model fit --kind scoop --data " + path("badnum.csv") + " --out " + path("m.json"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(fs::file_size(path("m.json")), before);
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos);
}

TEST_F(ModelCli, PaperTablesFitAndInvert) {
  // The paper's six representative pour rows (written here: the test owns its data).
  const std::string pour = path("pour.csv");
  std::ofstream(pour)
      << "angle_deg,inscoop_mg,accel,poured_mg\n25,584.0,0.4,100.2\n26,656.3,0.4,118.3\n"
         "27,430.9,0.4,45.3\n28,555.0,0.4,84.9\n29,521.4,0.4,93.4\n30,423.0,0.4,78.5\n";
  CliResult fit = run("model fit --kind pour --data " + pour + " --out " + path("pour.json"));
  ASSERT_EQ(fit.exit_code, 0) << fit.out;
  CliResult inv = run("model invert --model " + path("pour.json") +
                      " --target 80 --fix inscoop_mg=550 --bounds angle_deg=25:30 --json");
  ASSERT_EQ(inv.exit_code, 0) << inv.out;
  const auto i = nlohmann::json::parse(inv.out);
  if (i["reachable"].get<bool>()) {
    EXPECT_LE(std::abs(i["residual_mg"].get<double>()), 0.01);
  } else {
    EXPECT_TRUE(i.contains("closest_reachable_mg"));
  }
}

}  // namespace
