// `granular scale read | info` through the CLI against the simulated MT-SICS balance
// (hil/balance_sim) on TCP, and their bad options.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "common/cli_runner.hpp"
#include "common/scratch.hpp"
#include "granular/balance_sim/simulated_balance.hpp"
#include "granular/cli/scale_commands.hpp"
#include "granular/common/errors.hpp"
#include "granular/supervisor/cell_config.hpp"

using granular::testing::run_cli;

namespace {

std::string run(const std::vector<std::string>& args) {
  return run_cli([](CLI::App& app) { granular::cli::add_scale_commands(app); }, args);
}

std::vector<nlohmann::json> json_lines(const std::string& out) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

struct ScaleCli : ::testing::Test {
  std::atomic<double> load_mg{61.23};
  std::unique_ptr<granular::balance_sim::SimulatedBalance> balance;
  std::string tcp;

  void SetUp() override {
    granular::balance_sim::SimulatedBalanceSettings s;
    s.load_mg = [this] { return load_mg.load(); };
    s.update_rate_hz = 100.0;
    s.settle_ms = 50;
    s.serial = "SIM-CLI-7";
    s.model = "GRANULAR-SIM";
    s.capacity_g = 120.0;
    balance = std::make_unique<granular::balance_sim::SimulatedBalance>(s);
    tcp = "127.0.0.1:" + std::to_string(balance->listen_tcp(0));
    balance->start();
  }
};

/// The message of the UsageError that `args` throws, or "" when none.
std::string usage_error(const std::vector<std::string>& args) {
  try {
    run(args);
  } catch (const granular::UsageError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_F(ScaleCli, ReadPrintsOneJsonObjectPerSample) {
  const auto lines = json_lines(run({"scale", "read", "--tcp", tcp, "--samples", "8", "--json"}));
  ASSERT_EQ(lines.size(), 8u);
  double last_t = -1.0;
  bool stable = false;
  for (const auto& l : lines) {
    ASSERT_EQ(l.size(), 3u) << l;
    EXPECT_GE(l["t_s"].get<double>(), last_t);
    last_t = l["t_s"].get<double>();
    EXPECT_NEAR(l["mass_mg"].get<double>(), 61.2, 1e-9) << l;
    stable = stable || l["stable"].get<bool>();
  }
  EXPECT_TRUE(stable) << "a steady load became stable within the samples";
  // The keys in this order, one object on one line.
  EXPECT_TRUE(std::regex_search(
      run({"scale", "read", "--tcp", tcp, "--json"}),
      std::regex(R"(^\{"t_s":[0-9.]+,"mass_mg":61\.2,"stable":(true|false)\}\n$)")));
}

TEST_F(ScaleCli, ReadWithoutJsonIsOneLinePerSample) {
  const std::string out = run({"scale", "read", "--tcp", tcp, "--samples", "3"});
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 3) << out;
  EXPECT_NE(out.find("61.2000 mg"), std::string::npos) << out;
}

TEST_F(ScaleCli, InfoPrintsTheIdentification) {
  const auto info = nlohmann::json::parse(run({"scale", "info", "--tcp", tcp}));
  EXPECT_EQ(info["kind"], "mt-sics");
  EXPECT_EQ(info["serial"], "SIM-CLI-7");
  EXPECT_EQ(info["model"], "GRANULAR-SIM");
  EXPECT_DOUBLE_EQ(info["capacity_g"].get<double>(), 120.0);
}

TEST_F(ScaleCli, TheCellFileNamesTheBalance) {
  granular::supervisor::CellConfig cell = granular::supervisor::builtin_simulated_cell();
  cell.kind = "hardware";
  cell.scale.kind = "mt-sics";
  cell.scale.tcp = tcp;
  const auto path = granular::testing::scratch_dir() / "balance-cell.yaml";
  std::ofstream(path) << granular::supervisor::to_yaml(cell);
  const auto info = nlohmann::json::parse(run({"scale", "info", "--cell", path.string()}));
  EXPECT_EQ(info["serial"], "SIM-CLI-7");

  cell.scale = {};
  const auto board = granular::testing::scratch_dir() / "board-cell.yaml";
  std::ofstream(board) << granular::supervisor::to_yaml(cell);
  EXPECT_NE(usage_error({"scale", "read", "--cell", board.string()}).find("scale.kind is board"),
            std::string::npos);
}

TEST_F(ScaleCli, ABalanceThatDoesNotAnswerIsACellFault) {
  balance->set_silent(true);
  EXPECT_THROW(run({"scale", "info", "--tcp", tcp, "--timeout-ms", "50"}), granular::CellFault);
  balance.reset();  // nothing listens any more
  EXPECT_THROW(run({"scale", "read", "--tcp", tcp, "--timeout-ms", "50"}), granular::CellFault);
}

TEST(ScaleCliOptions, BadOptionsAreUsageErrors) {
  EXPECT_NE(
      usage_error({"scale", "read"}).find("exactly one of --cell FILE, --device PATH or --tcp"),
      std::string::npos);
  EXPECT_NE(usage_error({"scale", "info", "--tcp", "h:1", "--device", "/dev/ttyUSB0"})
                .find("exactly one of"),
            std::string::npos);
  EXPECT_NE(usage_error({"scale", "read", "--tcp", "h:1", "--baud", "9600"})
                .find("--baud applies to --device only"),
            std::string::npos);
  EXPECT_NE(usage_error({"scale", "read", "--device", "/dev/ttyUSB0", "--baud", "1234"})
                .find("--baud must be one of"),
            std::string::npos);
  EXPECT_NE(usage_error({"scale", "read", "--tcp", "nohost"}).find("HOST:PORT"), std::string::npos);
  EXPECT_NE(
      usage_error({"scale", "read", "--cell", "/nonexistent/cell.yaml"}).find("cannot be read"),
      std::string::npos);
  EXPECT_THROW(run({"scale", "read", "--tcp", "h:1", "--samples", "0"}),
               granular::testing::CliParseError);
  EXPECT_THROW(run({"scale", "read", "--tcp", "h:1", "--samples", "many"}),
               granular::testing::CliParseError);
  EXPECT_THROW(run({"scale"}), granular::testing::CliParseError);
}

TEST(ScaleCliOptions, CalibrateAndIdentifyNeedAHardwareCellWhoseBoardWeighs) {
  EXPECT_THROW(run({"scale", "calibrate", "--cell", "c.yaml"}), granular::testing::CliParseError)
      << "--mass-mg is required";
  EXPECT_THROW(run({"scale", "identify"}), granular::testing::CliParseError)
      << "--cell is required";
  granular::supervisor::CellConfig cell = granular::supervisor::builtin_simulated_cell();
  const auto simulated = granular::testing::scratch_dir() / "simulated-cell.yaml";
  std::ofstream(simulated) << granular::supervisor::to_yaml(cell);
  EXPECT_NE(usage_error({"scale", "calibrate", "--cell", simulated.string(), "--mass-mg", "20000"})
                .find("is a simulated cell"),
            std::string::npos);
  cell.kind = "hardware";
  cell.scale.kind = "mt-sics";
  cell.scale.tcp = "127.0.0.1:1";
  const auto balance = granular::testing::scratch_dir() / "balance-weighs-cell.yaml";
  std::ofstream(balance) << granular::supervisor::to_yaml(cell);
  EXPECT_NE(usage_error({"scale", "identify", "--cell", balance.string()})
                .find("weighs on an MT-SICS balance"),
            std::string::npos);
  EXPECT_NE(usage_error({"scale", "calibrate", "--cell", balance.string(), "--mass-mg", "-3"})
                .find("--mass-mg must be > 0"),
            std::string::npos);
  EXPECT_NE(usage_error({"scale", "identify", "--cell", balance.string(), "--record-s", "1"})
                .find("--record-s must be 2..60"),
            std::string::npos);
}
