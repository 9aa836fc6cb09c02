// Bad input everywhere a user or a bus can give it: CLI arguments, cell files, suite CSV,
// model files, store files (through the `granular` binary: exit 2 and a message naming the
// problem, nothing written), and random CAN frames to the firmware and to the host client
// (no crash, counted, the link still works).
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <random>

#include "granular/can/in_memory_bus.hpp"
#include "granular/endeffector/end_effector_client.hpp"
#include "granular/firmware/sim/pan_model.hpp"
#include "granular/firmware/sim/simulated_board.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

struct CliRun {
  int exit_code;
  std::string out;  ///< stdout and stderr
};

CliRun granular_cli(const std::string& args) {
  const std::string cmd = std::string(GRANULAR_BINARY_DIR) + "/bin/granular " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) out += buf.data();
  const int status = ::pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), out};
}

struct Dir {
  Dir()
      : path(fs::temp_directory_path() / fmt::format("granular-bad-input-{}-{}", ::getpid(), n++)) {
    fs::create_directories(path);
  }
  ~Dir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string file(const std::string& name, const std::string& text) const {
    std::ofstream(path / name, std::ios::binary) << text;
    return (path / name).string();
  }
  [[nodiscard]] std::size_t entries() const {
    return static_cast<std::size_t>(
        std::distance(fs::directory_iterator(path), fs::directory_iterator()));
  }
  fs::path path;
  static inline int n = 0;
};

void expect_usage_error(const std::string& args, const std::string& mentions) {
  const CliRun r = granular_cli(args);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.out;
  EXPECT_NE(r.out.find(mentions), std::string::npos) << args << "\n" << r.out;
  EXPECT_EQ(r.out.find("Segmentation"), std::string::npos);
}

}  // namespace

TEST(BadInput, CliArguments) {
  expect_usage_error("no-such-command", "no-such-command");
  expect_usage_error("bench", "--suite");
  expect_usage_error("bench --suite paper --seeds many", "--seeds");
  expect_usage_error("bench --suite paper --seeds 0", "--seeds 0");
  expect_usage_error("bench --suite paper --strategy gpr,turbo", "turbo");
  expect_usage_error("bench --suite random:0", "random");
  expect_usage_error("model predict", "--model");
}

TEST(BadInput, SuiteCsvNamesLineAndColumnAndWritesNothing) {
  Dir d;
  const std::string out_dir = (d.path / "out").string();
  expect_usage_error(fmt::format("bench --suite {} --out {}",
                                 d.file("a.csv", "target_mg,container_mg\n50,2000\n"), out_dir),
                     "no column 'seed'");
  expect_usage_error(
      fmt::format("bench --suite {} --out {}",
                  d.file("b.csv", "target_mg,container_mg,seed\n50,2000,1\n50,2k,2\n"), out_dir),
      "line 3 column 2 (container_mg)");
  expect_usage_error(
      fmt::format("bench --suite {} --out {}",
                  d.file("c.csv", std::string("\x89PNG\r\n\x1a\n\0\0", 10)), out_dir),
      "no column");
  expect_usage_error(fmt::format("bench --suite {}/missing.csv --out {}", d.path.string(), out_dir),
                     "cannot read");
  EXPECT_FALSE(fs::exists(out_dir)) << "refused input must not create the report directory";
}

TEST(BadInput, CellFiles) {
  Dir d;
  expect_usage_error(fmt::format("bench --suite paper --cell {}", d.file("empty.yaml", "")),
                     "empty.yaml");
  expect_usage_error(
      fmt::format("bench --suite paper --cell {}", d.file("junk.yaml", "{{{ not: [yaml")),
      "junk.yaml");
  expect_usage_error(fmt::format("bench --suite paper --cell {}",
                                 d.file("partial.yaml", "name: x\nkind: simulated\n")),
                     "missing key");
  expect_usage_error(fmt::format("bench --suite paper --cell {}/none.yaml", d.path.string()),
                     "none.yaml");
}

TEST(BadInput, ModelFiles) {
  Dir d;
  const std::string at = "--at score=3,container_mg=2000";
  expect_usage_error(
      fmt::format("model predict --model {} {}", d.file("not.json", "this is not json"), at),
      "not.json");
  expect_usage_error(
      fmt::format(
          "model predict --model {} {}",
          d.file("v.json", R"({"format": "granular-gpr-model", "version": 999, "kind": "scoop"})"),
          at),
      "version");
  expect_usage_error(
      fmt::format("model predict --model {} {}", d.file("t.json", R"({"version": 1)"), at),
      "t.json");
  expect_usage_error(fmt::format("model predict --model {}/none.json {}", d.path.string(), at),
                     "none.json");
}

TEST(BadInput, StoreFiles) {
  Dir d;
  // The command must exist: a build without it fails here rather than skipping.
  ASSERT_NE(granular_cli("--help").out.find("\n  store "), std::string::npos)
      << "granular has no `store` command";
  const CliRun r = granular_cli(
      fmt::format("store export --csv --store {}", d.file("s.sqlite", "garbage, not a database")));
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("s.sqlite"), std::string::npos) << r.out;
  std::ifstream still(d.path / "s.sqlite");
  std::string content((std::istreambuf_iterator<char>(still)), std::istreambuf_iterator<char>());
  EXPECT_EQ(content, "garbage, not a database") << "a refused file must be left as it was";

  // A truncated database (a valid SQLite header, then nothing): refused, left as it was.
  const std::string truncated = std::string("SQLite format 3\0", 16) +
                                std::string("\x10\x00\x01\x01", 4) + std::string(200, '\0');
  const std::string t = d.file("t.sqlite", truncated);
  const CliRun rt = granular_cli(fmt::format("store export --csv --store {}", t));
  EXPECT_EQ(rt.exit_code, 2) << rt.out;
  EXPECT_NE(rt.out.find("t.sqlite"), std::string::npos) << rt.out;
  std::ifstream tin(t, std::ios::binary);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(tin)), std::istreambuf_iterator<char>()),
            truncated);

  // A store that does not exist: refused, and not created by an export.
  const fs::path none = d.path / "none.sqlite";
  const CliRun rn = granular_cli(fmt::format("store export --csv --store {}", none.string()));
  EXPECT_EQ(rn.exit_code, 2) << rn.out;
  EXPECT_NE(rn.out.find("none.sqlite"), std::string::npos) << rn.out;
  EXPECT_FALSE(fs::exists(none)) << "exporting must not create a store";
}

namespace {

struct BoardLink {
  BoardLink() {
    bridge = clock.schedule_periodic("board", 1ms, [this](granular::Nanoseconds now) {
      while (auto f = board_bus->receive()) board.deliver(*f);
      board.run_until(static_cast<std::uint64_t>(now.count() / 1000));
      granular::protocol::CanFrame out;
      while (board.pop_transmit(out)) board_bus->send(out);
    });
  }
  ~BoardLink() { clock.cancel(bridge); }
  granular::VirtualClock clock;
  std::shared_ptr<granular::can::InMemoryHub> hub = granular::can::InMemoryHub::create("mem:bad");
  std::unique_ptr<granular::can::InMemoryBus> host_bus = hub->endpoint();
  std::unique_ptr<granular::can::InMemoryBus> board_bus = hub->endpoint();
  std::unique_ptr<granular::can::InMemoryBus> intruder = hub->endpoint();
  granular::firmware::sim::PanModel pan{granular::firmware::sim::PanModelConfig{}};
  granular::firmware::sim::SimulatedBoard board{pan, 1};
  granular::endeffector::EndEffectorClient client{clock, *host_bus, 1};
  granular::Clock::ActivityId bridge;
};

granular::protocol::CanFrame random_frame(std::mt19937_64& rng) {
  granular::protocol::CanFrame f;
  f.id = static_cast<std::uint16_t>(rng() % 0x800);
  f.length = static_cast<std::uint8_t>(rng() % 9);
  for (auto& b : f.data) b = static_cast<std::uint8_t>(rng());
  return f;
}

}  // namespace

TEST(BadInput, RandomCanFramesNeitherCrashNorBreakTheLink) {
  BoardLink link;
  link.clock.sleep_for(50ms);
  link.client.connect();
  std::mt19937_64 rng(77);
  // 20000 random frames from a third node, to the board and the host alike, 20 per ms.
  for (int ms = 0; ms < 1000; ++ms) {
    for (int i = 0; i < 20; ++i) link.intruder->send(random_frame(rng));
    link.clock.sleep_for(1ms);
  }
  // Whatever they did (some may have been valid commands: clear them), the link works.
  link.clock.sleep_for(500ms);
  link.client.stop_vibration();
  link.client.clear_faults();
  const auto r = link.client.get_filter_config();
  EXPECT_TRUE(r.ok()) << r.result.message;
  const auto& faults = link.board.application().faults();
  EXPECT_GT(faults.can_malformed, 0u) << "malformed frames of known ids are counted";
  EXPECT_TRUE(link.client.board_alive());
}
