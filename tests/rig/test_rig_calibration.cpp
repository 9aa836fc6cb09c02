// Commissioning the board's load cell on the rig (label hil): a rig started with a board
// fresh from flashing (`granular rig up --board-uncalibrated`) refuses to dispense;
// `granular scale calibrate` and `granular scale identify` run as a person would run them,
// their prompts answered with lines on stdin and the test weight put on the pan with
// `granular rig weight` when they ask; then a dispense lands within +/-1 mg by the world's
// truth.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "granular/rig/child_process.hpp"
#include "granular/rig/world_link.hpp"
#include "rig_test_support.hpp"

namespace granular::rig {
namespace {

using namespace std::chrono_literals;
using test::granular;
using test::RunResult;

std::string read_text(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// `granular ARGS...` with its stdin on a pipe: the test answers its prompts.
class Interactive {
 public:
  Interactive(const std::vector<std::string>& args, std::filesystem::path log)
      : log_(std::move(log)) {
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe2");
    write_fd_ = fds[1];
    std::vector<std::string> argv = {
        (std::filesystem::path(GRANULAR_BINARY_DIR) / "bin" / "granular").string()};
    argv.insert(argv.end(), args.begin(), args.end());
    ChildOptions opt;
    opt.log_path = log_.string();
    opt.stdin_fd = fds[0];
    process_ = std::make_unique<ChildProcess>(argv, opt);
    close(fds[0]);
  }
  ~Interactive() {
    if (write_fd_ >= 0) close(write_fd_);
    process_->terminate();
  }
  Interactive(const Interactive&) = delete;
  Interactive& operator=(const Interactive&) = delete;

  /// Waits until the output holds `text` (false if the program ended or at the deadline).
  bool wait_for(const std::string& text, std::chrono::milliseconds timeout = 30000ms) {
    const auto deadline = clock_.now() + timeout;
    while (clock_.now() < deadline) {
      if (read_text(log_).find(text) != std::string::npos) return true;
      if (!process_->running()) return read_text(log_).find(text) != std::string::npos;
      clock_.sleep_for(20ms);
    }
    return false;
  }
  /// Presses Enter.
  void enter() { ASSERT_EQ(::write(write_fd_, "\n", 1), 1); }
  /// Waits for the program to end; its status and output.
  RunResult finish(std::chrono::milliseconds timeout = 60000ms) {
    const auto deadline = clock_.now() + timeout;
    while (process_->running() && clock_.now() < deadline) clock_.sleep_for(20ms);
    RunResult r;
    r.status = process_->running() ? -1 : process_->exit_status().value_or(-1);
    process_->terminate();
    r.output = read_text(log_);
    return r;
  }

 private:
  std::filesystem::path log_;
  int write_fd_ = -1;
  std::unique_ptr<ChildProcess> process_;
  SteadyClock clock_;
};

/// The last line of `output` that is a JSON object.
nlohmann::json last_json(const std::string& output) {
  const auto start = output.rfind("\n{");
  const std::string line = output.substr(start == std::string::npos ? 0 : start + 1);
  return nlohmann::json::parse(line.substr(0, line.find('\n')));
}

class RigCalibration : public test::RigFolderTest {
 protected:
  RigCalibration() : RigFolderTest("calibration") {}
  RunResult weight(const std::vector<std::string>& args) {
    std::vector<std::string> a = {"rig", "weight", "--dir", dir_.string()};
    a.insert(a.end(), args.begin(), args.end());
    return granular(a, dir_ / "weight.log");
  }
};

TEST_F(RigCalibration, AnUncalibratedBoardIsCalibratedAndIdentifiedThenADispenseLands) {
  constexpr double kMaterialMg = 3500.0;
  const RunResult up =
      granular({"rig", "up", "--detach", "--dir", dir_.string(), "--board-uncalibrated",
                "--camera-period-s", "0.2", "--mass-mg", "3500", "--seed", "3"},
               dir_ / "up.log");
  ASSERT_EQ(up.status, 0) << up.output;
  const std::string cell = (dir_ / "hil.yaml").string();
  // gpr with the fixture's trained store (the untrained baseline takes minutes longer).
  const std::string store = test::trained_rig_store(dir_).string();
  const std::vector<std::string> dispense = {"dispense", "--cell",  cell,  "--target",
                                             "40",       "--store", store, "--json"};

  // Refused: the board is not calibrated, and the message names the command.
  const RunResult refused = granular(dispense, dir_ / "refused.log", 60000ms);
  EXPECT_NE(refused.status, 0) << refused.output;
  EXPECT_NE(refused.output.find("granular scale calibrate --cell"), std::string::npos)
      << refused.output;

  // A usage error, not a calibration: nobody answers (stdin at its end at once).
  const RunResult unanswered = granular(
      {"scale", "calibrate", "--cell", cell, "--mass-mg", "20000"}, dir_ / "unanswered.log");
  EXPECT_EQ(unanswered.status, 2) << unanswered.output;
  EXPECT_NE(unanswered.output.find("standard input ended"), std::string::npos) << unanswered.output;

  {  // scale calibrate: the empty pan, the weight, the empty source container as the zero.
    Interactive cal({"scale", "calibrate", "--cell", cell, "--mass-mg", "20000"},
                    dir_ / "calibrate.log");
    ASSERT_TRUE(cal.wait_for("Empty the pan")) << read_text(dir_ / "calibrate.log");
    cal.enter();
    ASSERT_TRUE(cal.wait_for("Put the known weight")) << read_text(dir_ / "calibrate.log");
    ASSERT_EQ(weight({"--mass-mg", "20000"}).status, 0);
    cal.enter();
    ASSERT_TRUE(cal.wait_for("Take the weight off")) << read_text(dir_ / "calibrate.log");
    // The rig's container always holds its material: a hand bearing the material's mass
    // stands in for the empty container.
    ASSERT_EQ(weight({"--lift-mg", "3500"}).status, 0);
    cal.enter();
    const RunResult r = cal.finish();
    ASSERT_EQ(r.status, 0) << r.output;
    ASSERT_EQ(weight({"--remove"}).status, 0);
    // The person waits for the pan to come to rest before the next step: identify fits one
    // step from a pan at rest (the world's pan rings down in about 2 s).
    SteadyClock person;
    person.sleep_for(3s);
    const auto out = last_json(r.output);
    std::printf("scale calibrate on the rig: %s\n", out.dump().c_str());
    EXPECT_TRUE(out.at("calibrated").get<bool>());
    // The world's load cell: 100 counts per mg.
    EXPECT_NEAR(out.at("gain_counts_per_g").get<double>(), 100000.0, 100000.0 * 2e-3);
  }
  {  // scale identify: a few grams put on all at once in the first second.
    Interactive id({"scale", "identify", "--cell", cell}, dir_ / "identify.log");
    ASSERT_TRUE(id.wait_for("Have a weight ready")) << read_text(dir_ / "identify.log");
    id.enter();
    ASSERT_EQ(weight({"--mass-mg", "5000"}).status, 0);
    const RunResult r = id.finish();
    ASSERT_EQ(r.status, 0) << r.output;
    ASSERT_EQ(weight({"--remove"}).status, 0);
    const auto out = last_json(r.output);
    std::printf("scale identify on the rig: %s\n", out.dump().c_str());
    EXPECT_NEAR(out.at("pan_natural_hz").get<double>(), 0.8, 0.12) << "the world's pan";
    EXPECT_NEAR(out.at("pan_damping").get<double>(), 0.8, 0.12);
  }

  // Now the board weighs: the material (the zero is the empty container), and a dispense.
  SteadyClock clock;
  auto link = WorldLink::open(dir_ / "world.link", clock);
  const double target_before = link.truth().in_target_mg;
  const RunResult d = granular(dispense, dir_ / "dispense.log", 360000ms);
  ASSERT_EQ(d.status, 0) << d.output;
  clock.sleep_for(300ms);  // the truth is published every 100 ms
  const double delivered_mg = link.truth().in_target_mg - target_before;
  std::printf("dispense on the freshly calibrated board: world truth %.2f mg\n", delivered_mg);
  EXPECT_NEAR(delivered_mg, 40.0, 1.0) << "by the world's truth";
  const auto result = last_json(d.output);
  EXPECT_NEAR(result.at("source_mg").get<double>(), kMaterialMg, 5.0)
      << "the calibrated zero is the empty container";
}

}  // namespace
}  // namespace granular::rig
