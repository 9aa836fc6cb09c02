// The CLI commands with fake backends: every error path, and the JSON of a dispense.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>

#include "common/cli_runner.hpp"
#include "common/fake_cell.hpp"
#include "common/scratch.hpp"
#include "granular/adapters/gpr_models.hpp"
#include "granular/cli/supervisor_commands.hpp"
#include "granular/common/errors.hpp"
#include "granular/common/stop.hpp"

namespace gsv = granular::supervisor;
namespace fs = std::filesystem;

namespace {

class FakeSession : public gsv::CellSession {
 public:
  FakeSession(const gsv::CellConfig& c, double source_mg, unsigned seed)
      : config_(c), cell_(clock_, source_mg, 2.0, seed) {}
  granular::Clock& clock() override { return clock_; }
  const gsv::CellConfig& config() const override { return config_; }
  gsv::CellPorts ports() override {
    gsv::CellPorts p = cell_.ports();
    if (!config_.simulated()) p.truth = nullptr;
    return p;
  }
  gsv::TruthProbe* referee() override { return config_.simulated() ? &cell_ : nullptr; }
  std::vector<std::pair<std::string, std::string>> status() override {
    return {{"scale", fmt::format("{:.1f} mg", cell_.in_source_mg())}};
  }

 private:
  gsv::CellConfig config_;
  granular::VirtualClock clock_;
  fake::FakeCell cell_;
};

/// A hardware session that counts how many are open at once (shared counters).
class CountedSession : public FakeSession {
 public:
  CountedSession(const gsv::CellConfig& c, std::shared_ptr<int> open, std::shared_ptr<int> most)
      : FakeSession(c, 2500.0, 7), open_(std::move(open)) {
    ++*open_;
    *most = std::max(*most, *open_);
  }
  ~CountedSession() override { --*open_; }
  CountedSession(const CountedSession&) = delete;
  CountedSession& operator=(const CountedSession&) = delete;

 private:
  std::shared_ptr<int> open_;
};

struct Cli {
  Cli() {
    store =
        granular::testing::scratch_file("cli-" + std::to_string(counter++) + ".sqlite").string();
    // Run logs and control sockets of this test process: its own state directory.
    const auto state = granular::testing::scratch_file("state");
    fs::create_directories(state);
    ::setenv("GRANULAR_STATE_DIR", state.c_str(), 1);
    b.open_simulated = [this](const gsv::CellConfig& c, const gsv::SimulatedCellOptions& o) {
      if (o.material == "unobtainium") throw granular::UsageError("unknown material unobtainium");
      last_options = o;
      return std::make_unique<FakeSession>(c, o.container_mg, static_cast<unsigned>(o.seed));
    };
    b.make_models = [this](const granular::store::TrialStore& s, const gsv::CellConfig& c) {
      auto m = std::make_unique<fake::FakeModels>();
      m->refit(s, c.name, c.material.name);
      return m;
    };
  }
  /// Runs the command line; returns stdout.
  std::string run(const std::vector<std::string>& args) {
    return granular::testing::run_cli(
        [this](CLI::App& app) { granular::cli::add_supervisor_commands(app, b); }, args);
  }
  gsv::CellBackends b;
  std::string store;
  gsv::SimulatedCellOptions last_options;
  static inline int counter = 0;
};

std::string write_file(const std::string& name, const std::string& text) {
  const fs::path p = granular::testing::scratch_file(name);
  std::ofstream(p) << text;
  return p.string();
}

}  // namespace

TEST(Commands, DispenseTrainsOnFirstUseThenPrintsTheJsonResult) {
  Cli cli;
  const std::string out = cli.run({"dispense", "--target", "55", "--container", "1800", "--seed",
                                   "4", "--store", cli.store, "--json", "--train-trials", "5"});
  const auto j = nlohmann::json::parse(out);
  EXPECT_DOUBLE_EQ(j["target_mg"].get<double>(), 55.0);
  EXPECT_TRUE(j["within_tolerance"].get<bool>());
  EXPECT_EQ(j["strategy"], "gpr");
  EXPECT_EQ(j["case"], "edge");
  EXPECT_NEAR(j["true_dispensed_mg"].get<double>(), 55.0, 1.0);
  EXPECT_DOUBLE_EQ(cli.last_options.container_mg, 1800.0);
  EXPECT_EQ(cli.last_options.seed, 4u);
  granular::store::TrialStore s(cli.store);
  EXPECT_GE(s.trial_count(granular::store::TrialKind::scoop, "simulated", "silica_sand_70mesh"),
            5u);
  ASSERT_EQ(s.dispenses().size(), 1u);
}

TEST(Commands, TheToleranceOptionReachesTheDispenseAndItsRecord) {
  Cli cli;
  const auto j =
      nlohmann::json::parse(cli.run({"dispense", "--target", "12", "--tolerance-mg", "0.5",
                                     "--strategy", "baseline", "--store", cli.store, "--json"}));
  EXPECT_DOUBLE_EQ(j["tolerance_mg"].get<double>(), 0.5);
  EXPECT_TRUE(j["within_tolerance"].get<bool>());
  EXPECT_NEAR(j["error_mg"].get<double>(), 0.0, 0.5);
  EXPECT_NEAR(j["true_dispensed_mg"].get<double>(), 12.0, 0.5);
  granular::store::TrialStore s(cli.store);
  ASSERT_EQ(s.dispenses().size(), 1u);
  EXPECT_DOUBLE_EQ(s.dispenses().back().tolerance_mg, 0.5);
  // Without the option: the cell file's tolerance (1 mg on the built-in cell).
  const auto plain = nlohmann::json::parse(cli.run(
      {"dispense", "--target", "30", "--strategy", "baseline", "--store", cli.store, "--json"}));
  EXPECT_DOUBLE_EQ(plain["tolerance_mg"].get<double>(), 1.0);
  // The text summary names the tolerance.
  const std::string text = cli.run({"dispense", "--target", "30", "--tolerance-mg", "2",
                                    "--strategy", "baseline", "--store", cli.store});
  EXPECT_NE(text.find("within tolerance +/- 2 mg"), std::string::npos) << text;
}

TEST(Commands, DispenseErrorPaths) {
  Cli cli;
  EXPECT_EQ(granular::testing::parse_error_kind([&] { cli.run({"dispense"}); }), "RequiredError");
  EXPECT_THROW(cli.run({"dispense", "--target", "abc"}), granular::testing::CliParseError);
  EXPECT_THROW(cli.run({"dispense", "--target", "4", "--store", cli.store}), granular::UsageError);
  // A tolerance outside 0.2..5 mg: the message names the option; nothing is dispensed.
  for (const char* bad : {"0.1", "5.1", "0", "-0.5", "inf"}) {
    try {
      cli.run({"dispense", "--target", "50", "--tolerance-mg", bad, "--store", cli.store});
      ADD_FAILURE() << "accepted --tolerance-mg " << bad;
    } catch (const granular::UsageError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("--tolerance-mg")), std::string::npos)
          << e.what();
    }
  }
  EXPECT_THROW(cli.run({"dispense", "--target", "50", "--tolerance-mg", "tight"}),
               granular::testing::CliParseError);
  EXPECT_FALSE(fs::exists(cli.store));  // refused before the store is opened
  EXPECT_THROW(cli.run({"dispense", "--target", "250", "--store", cli.store}),
               granular::UsageError);
  EXPECT_THROW(cli.run({"dispense", "--target", "50", "--strategy", "magic", "--store", cli.store}),
               granular::UsageError);
  EXPECT_THROW(cli.run({"dispense", "--target", "50", "--container", "-3", "--store", cli.store}),
               granular::UsageError);
  EXPECT_THROW(
      cli.run({"dispense", "--target", "50", "--material", "unobtainium", "--store", cli.store}),
      granular::UsageError);
  EXPECT_THROW(cli.run({"dispense", "--target", "200", "--container", "350", "--strategy",
                        "baseline", "--store", cli.store}),
               granular::UsageError);  // more than the source holds minus the reserve
  EXPECT_THROW(cli.run({"dispense", "--target", "50", "--cell", "/nonexistent.yaml"}),
               granular::UsageError);
  EXPECT_THROW(cli.run({"dispense", "--target", "50", "--store", "/proc/forbidden/x.sqlite"}),
               granular::UsageError);
  const std::string bad_store = write_file("bad.sqlite", std::string(200, 'x'));
  EXPECT_THROW(cli.run({"dispense", "--target", "50", "--store", bad_store}), granular::UsageError);
  EXPECT_THROW(cli.run({"dispense", "--target", "50", "--train-trials", "0", "--store", cli.store}),
               granular::UsageError);

  gsv::CellConfig hw = gsv::builtin_simulated_cell();
  hw.kind = "hardware";
  hw.name = "lab";
  const std::string hw_file = write_file("hw.yaml", gsv::to_yaml(hw));
  EXPECT_THROW(cli.run({"dispense", "--target", "50", "--cell", hw_file, "--seed", "3"}),
               granular::UsageError);
  EXPECT_THROW(cli.run({"dispense", "--target", "50", "--cell", hw_file, "--strategy", "oracle"}),
               granular::UsageError);
  EXPECT_THROW(cli.run({"dispense", "--target", "50", "--cell", hw_file, "--store", cli.store}),
               granular::CellFault);  // no hardware drivers in these backends
  const std::string broken = write_file("broken.yaml", gsv::to_yaml(hw) + "speed: 3\n");
  try {
    cli.run({"dispense", "--target", "50", "--cell", broken});
    FAIL();
  } catch (const granular::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key speed"), std::string::npos);
  }
}

TEST(Commands, BaselineAndTheStoreExport) {
  Cli cli;
  const std::string text =
      cli.run({"dispense", "--target", "30", "--strategy", "baseline", "--store", cli.store});
  EXPECT_NE(text.find("strategy baseline"), std::string::npos) << text;
  EXPECT_NE(text.find("within tolerance"), std::string::npos) << text;
  const std::string csv = cli.run({"store", "export", "--csv", "--store", cli.store});
  EXPECT_EQ(csv.rfind("id,dispense_id,kind,", 0), 0u) << csv;
  EXPECT_NE(csv.find(",shake,"), std::string::npos);
  const std::string d =
      cli.run({"store", "export", "--csv", "--table", "dispenses", "--store", cli.store});
  EXPECT_NE(d.find(",baseline,30,"), std::string::npos) << d;
  EXPECT_THROW(cli.run({"store", "export", "--store", cli.store}), granular::UsageError);
  EXPECT_THROW(cli.run({"store", "export", "--csv", "--table", "x", "--store", cli.store}),
               granular::UsageError);
  EXPECT_THROW(cli.run({"store", "export", "--csv", "--store", "/nonexistent/s.sqlite"}),
               granular::UsageError);
}

TEST(Commands, MismatchNamesReachTheSimulatedCellAndAHardwareCellRefusesThem) {
  Cli cli;
  cli.b.mismatches = {{"glare", "a glare"}, {"pan-off", "the pan"}};
  (void)cli.run({"dispense", "--target", "40", "--strategy", "baseline", "--mismatch",
                 "glare,pan-off", "--store", cli.store});
  EXPECT_EQ(cli.last_options.mismatches, (std::vector<std::string>{"glare", "pan-off"}));
  // A store without trials: status reports every part, models not ready (exit 1).
  const std::string empty = granular::testing::scratch_file("empty-status.sqlite").string();
  EXPECT_THROW(cli.run({"status", "--mismatch", "all", "--mismatch", "glare", "--store", empty}),
               granular::CellFault);
  EXPECT_EQ(cli.last_options.mismatches, (std::vector<std::string>{"all", "glare"}));
  EXPECT_THROW(cli.run({"status", "--store", empty}), granular::CellFault);
  EXPECT_TRUE(cli.last_options.mismatches.empty());
  gsv::CellConfig hw = gsv::builtin_simulated_cell();
  hw.kind = "hardware";
  hw.name = "lab";
  const std::string hw_file = write_file("hw-mismatch.yaml", gsv::to_yaml(hw));
  try {
    cli.run({"status", "--cell", hw_file, "--mismatch", "glare"});
    FAIL();
  } catch (const granular::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("--mismatch"), std::string::npos) << e.what();
  }
}

TEST(Commands, StatusAndTrain) {
  Cli cli;
  // A fresh store: the models are not ready, so status reports every part and fails.
  try {
    (void)cli.run({"status", "--container", "1234", "--store", cli.store});
    FAIL() << "status was ready without trained models";
  } catch (const granular::CellFault& e) {
    EXPECT_STREQ(e.what(), "not ready: models");
  }
  const std::string trained = cli.run({"train", "--trials", "4", "--store", cli.store});
  EXPECT_NE(trained.find("4 scoop"), std::string::npos) << trained;
  EXPECT_NE(trained.find("models ready"), std::string::npos) << trained;
  EXPECT_THROW(cli.run({"train", "--trials", "-1", "--store", cli.store}), granular::UsageError);
  const std::string status = cli.run({"status", "--container", "1234", "--store", cli.store});
  EXPECT_NE(status.find("cell: simulated (simulated)"), std::string::npos) << status;
  EXPECT_NE(status.find("cell: ready: scale: 1234.0 mg"), std::string::npos) << status;
  EXPECT_NE(status.find("store: ready: "), std::string::npos) << status;
  EXPECT_NE(status.find("models: ready: scoop model ready, pour model ready"), std::string::npos)
      << status;
}

TEST(Commands, StatusReportsEachHardwarePartAndWorksWithPartsDown) {
  Cli cli;
  cli.b.probe_hardware = [](const gsv::CellConfig&) {
    return std::vector<gsv::PartStatus>{{"board", true, "node 1: calibrated, faults active 0x0000"},
                                        {"robot", false, "EGM on port 6510: no packet within 1 s"},
                                        {"camera", true, "/dev/video0 (640x480)"}};
  };
  gsv::CellConfig hw = gsv::builtin_simulated_cell();
  hw.kind = "hardware";
  hw.name = "lab-status";
  const std::string hw_file = write_file("hw-status.yaml", gsv::to_yaml(hw));
  // The robot is down and the store has no models: every part is still reported, and the
  // exit names the ones not ready.
  std::string what;
  try {
    (void)cli.run({"status", "--cell", hw_file, "--store", cli.store});
  } catch (const granular::CellFault& e) {
    what = e.what();
  }
  EXPECT_EQ(what, "not ready: robot, models");
}

TEST(Commands, HardwareTrainingAndRecoveryNeedAConfirmationWithoutATerminal) {
  Cli cli;
  int opened = 0;
  cli.b.open_hardware = [&](const gsv::CellConfig& c) -> std::unique_ptr<gsv::CellSession> {
    ++opened;
    return std::make_unique<FakeSession>(c, 2500.0, 7);
  };
  gsv::CellConfig hw = gsv::builtin_simulated_cell();
  hw.kind = "hardware";
  hw.name = "lab-confirm";
  const std::string hw_file = write_file("hw-confirm.yaml", gsv::to_yaml(hw));
  // The test's stdin is not a terminal (ctest), so nobody can be asked.
  if (::isatty(STDIN_FILENO) != 0) GTEST_SKIP() << "stdin is a terminal";
  try {
    cli.run({"train", "--trials", "3", "--cell", hw_file, "--store", cli.store});
    FAIL() << "training started without a confirmation";
  } catch (const granular::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("pass --yes"), std::string::npos) << e.what();
  }
  EXPECT_EQ(opened, 0) << "the cell was opened before the confirmation";
  try {
    cli.run({"dispense", "--target", "40", "--cell", hw_file, "--store", cli.store,
             "--train-trials", "3"});
    FAIL() << "the first-use training started without a confirmation";
  } catch (const granular::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("training cycles will move the arm"), std::string::npos)
        << e.what();
  }
  {
    granular::store::TrialStore s(cli.store);
    EXPECT_EQ(s.trial_count(granular::store::TrialKind::scoop, "lab-confirm", "silica_sand_70mesh"),
              0u);
  }
  const std::string trained =
      cli.run({"train", "--trials", "3", "--cell", hw_file, "--store", cli.store, "--yes"});
  EXPECT_NE(trained.find("3 scoop"), std::string::npos) << trained;
}

TEST(Commands, AStopDuringADispenseRecordsItAborted) {
  Cli cli;
  auto inner = cli.b.open_simulated;
  cli.b.open_simulated = [inner](const gsv::CellConfig& c, const gsv::SimulatedCellOptions& o) {
    auto session = inner(c, o);
    // The operator presses Ctrl-C 3 s into the dispense (virtual time of the session).
    session->clock().schedule_periodic(
        "operator", std::chrono::hours(1),
        [](granular::Nanoseconds) { granular::request_stop(granular::StopReason::sigint); },
        std::chrono::seconds(3));
    return session;
  };
  EXPECT_THROW(
      cli.run({"dispense", "--target", "40", "--strategy", "baseline", "--store", cli.store}),
      granular::Aborted);
  granular::store::TrialStore s(cli.store);
  ASSERT_EQ(s.dispenses().size(), 1u);
  EXPECT_EQ(s.dispenses()[0].state, granular::store::DispenseState::aborted);
  EXPECT_NE(s.dispenses()[0].message.find("SIGINT"), std::string::npos);
  granular::clear_stop();
}

TEST(Commands, StopRefusesBadRequestsAndSaysWhenNothingRuns) {
  Cli cli;
  gsv::CellConfig hw = gsv::builtin_simulated_cell();
  hw.kind = "hardware";
  hw.name = "lab-stop";
  const std::string hw_file = write_file("hw-stop.yaml", gsv::to_yaml(hw));
  const std::string sim_file =
      write_file("sim-stop.yaml", gsv::to_yaml(gsv::builtin_simulated_cell()));
  EXPECT_EQ(granular::testing::parse_error_kind([&] { cli.run({"stop"}); }), "RequiredError");
  EXPECT_THROW(cli.run({"stop", "--cell", hw_file, "--request", "explode"}), granular::UsageError);
  EXPECT_THROW(cli.run({"stop", "--cell", sim_file}), granular::UsageError);
  EXPECT_THROW(cli.run({"stop", "--cell", "/nonexistent.yaml"}), granular::UsageError);
  try {
    cli.run({"stop", "--cell", hw_file});
    FAIL();
  } catch (const granular::CellFault& e) {
    EXPECT_NE(std::string(e.what()).find("no granular is running"), std::string::npos) << e.what();
  }
  EXPECT_THROW(
      cli.run({"dispense", "--target", "40", "--speed-scale", "0.05", "--store", cli.store}),
      granular::UsageError);
  EXPECT_THROW(cli.run({"dispense", "--target", "40", "--progress", "loud", "--store", cli.store}),
               granular::UsageError);
  EXPECT_THROW(
      cli.run({"dispense", "--target", "40", "--log-level", "chatty", "--store", cli.store}),
      granular::UsageError);
}

namespace {

// A hardware cell's transports (the EGM port the controller streams to) serve one session at a
// time, as the real HardwareCell's bind does: a dispense on a store without trained models
// trains first and must not hold its own session open while training opens another.
TEST(SupervisorCommands, ADispenseThatTrainsFirstOpensOneHardwareSessionAtATime) {
  Cli cli;
  auto open = std::make_shared<int>(0);
  auto most = std::make_shared<int>(0);
  auto opened = std::make_shared<int>(0);
  cli.b.open_hardware = [open, most,
                         opened](const gsv::CellConfig& c) -> std::unique_ptr<gsv::CellSession> {
    if (*open > 0) throw granular::CellFault("EGM UDP: bind 0.0.0.0:6511: Address already in use");
    ++*opened;
    return std::make_unique<CountedSession>(c, open, most);
  };
  gsv::CellConfig hw = gsv::builtin_simulated_cell();
  hw.kind = "hardware";
  hw.name = "lab";
  const std::string hw_file = write_file("hw-train.yaml", gsv::to_yaml(hw));
  try {
    cli.run({"dispense", "--target", "50", "--cell", hw_file, "--store", cli.store,
             "--train-trials", "4", "--json", "--yes"});
  } catch (const granular::CellFault& e) {
    EXPECT_EQ(std::string(e.what()).find("already in use"), std::string::npos) << e.what();
  }
  EXPECT_GE(*opened, 3) << "the dispense's first session, training's, and the dispense's own";
  EXPECT_EQ(*most, 1) << "two hardware sessions were open at once";
  EXPECT_EQ(*open, 0) << "a session outlived the command";
}

}  // namespace

TEST(Commands, TrainTransferNamesWhatEachModelWasTransferredFrom) {
  Cli cli;
  // The product's GPR models (the fake ones know no transfer): what train fits and prints.
  cli.b.make_models = granular::adapters::make_gpr_models;
  const gsv::CellConfig cell = gsv::builtin_simulated_cell();
  {
    granular::store::TrialStore store(cli.store);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> score(0.5, 6.0), mass(1000, 3000), angle(30, 80),
        accel(0.2, 1.0), inscoop(100, 400);
    const std::pair<std::string, int> materials[] = {
        {cell.material.name, 20}, {"other_a", 40}, {"other_b", 40}};
    for (const auto& [material, n] : materials) {
      const double density = material == "other_a" ? 1.5 : material == "other_b" ? 0.6 : 1.0;
      const granular::store::TrialHeader header{.cell = cell.name, .material = material};
      for (int i = 0; i < n; ++i) {
        const double sc = score(rng), ms = mass(rng);
        store.add_trial({header, granular::store::ScoopTrial{
                                     .score = sc,
                                     .container_mg = ms,
                                     .scooped_mg = density * fake::scoop_mean_mg(sc, ms)}});
        const gsv::PourParams pp{angle(rng), accel(rng)};
        const double in = inscoop(rng);
        store.add_trial(
            {header, granular::store::PourTrial{.angle_deg = pp.angle_deg,
                                                .accel_factor = pp.accel_factor,
                                                .inscoop_mg = in,
                                                .poured_mg = in * fake::pour_fraction(pp)}});
      }
    }
  }
  const std::string plain = cli.run({"train", "--refit-only", "--store", cli.store});
  EXPECT_NE(plain.find("20 scoop, 20 pour"), std::string::npos) << plain;
  EXPECT_EQ(plain.find("transferred"), std::string::npos) << plain;
  const std::string moved = cli.run({"train", "--refit-only", "--transfer", "--store", cli.store});
  EXPECT_NE(moved.find("models ready"), std::string::npos) << moved;
  EXPECT_NE(moved.find("scoop model: transferred from other_a (40 trials), other_b (40 trials)"),
            std::string::npos)
      << moved;
  EXPECT_NE(moved.find("pour model: transferred from other_a (40 trials), other_b (40 trials)"),
            std::string::npos)
      << moved;
  // The choice is kept in the store: later commands fit the models the same way.
  {
    const granular::store::TrialStore store(cli.store);
    const auto choice = store.model_choice(cell.name, cell.material.name);
    ASSERT_TRUE(choice.has_value());
    EXPECT_TRUE(choice->transfer);
    EXPECT_EQ(choice->transferred_from, "other_a (40 trials), other_b (40 trials)");
  }
  const std::string status = cli.run({"status", "--store", cli.store});
  EXPECT_NE(status.find("fitted with transfer from other_a (40 trials), other_b (40 trials)"),
            std::string::npos)
      << status;
  // A plain train afterwards is the plain fit again.
  (void)cli.run({"train", "--refit-only", "--store", cli.store});
  EXPECT_FALSE(
      granular::store::TrialStore(cli.store).model_choice(cell.name, cell.material.name)->transfer);
  EXPECT_EQ(cli.run({"status", "--store", cli.store}).find("transfer"), std::string::npos);
}
