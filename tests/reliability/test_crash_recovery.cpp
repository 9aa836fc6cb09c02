// kill -9 of the host in the middle of a dispense: `granular dispense` on the built-in
// simulated cell with a store file is killed once it has committed trials of the running
// dispense; the store must then open (SQLite integrity check), hold every trial seen before
// the kill and the dispense as unfinished; the supervisor's recovery on a fresh cell marks
// it recovered without losing a trial.
#include <fcntl.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "granular/cell/simulated_cell.hpp"
#include "granular/store/store.hpp"
#include "granular/supervisor/supervisor.hpp"

extern char** environ;

namespace fs = std::filesystem;
using granular::store::DispenseState;
using granular::store::TrialStore;

namespace {

pid_t spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

struct Progress {
  std::size_t trials = 0;
  bool running = false;
};

/// What the store shows now; zero while the file does not exist yet.
Progress peek(const fs::path& store) {
  if (!fs::exists(store) || fs::file_size(store) == 0) return {};
  try {
    TrialStore s(store);
    Progress p;
    p.trials = s.all_trials().size();
    p.running = !s.unfinished_dispenses().empty();
    return p;
  } catch (const std::exception&) {
    return {};  // busy or being created: look again
  }
}

}  // namespace

TEST(CrashRecovery, KillNineMidDispenseLosesNoTrialAndRecovers) {
  const fs::path dir = fs::temp_directory_path() / fmt::format("granular-crash-{}", ::getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path store = dir / "store.sqlite";
  const pid_t pid = spawn({std::string(GRANULAR_BINARY_DIR) + "/bin/granular", "dispense",
                           "--target", "60", "--container", "1500", "--strategy", "baseline",
                           "--seed", "3", "--store", store.string()});
  ASSERT_GT(pid, 0);
  // Wait until the running dispense has committed at least two trials (pile strokes or a
  // scoop), at most 45 s of wall time.
  Progress seen;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(45);
  while (std::chrono::steady_clock::now() < deadline) {
    seen = peek(store);
    if (seen.running && seen.trials >= 2) break;
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid)
      FAIL() << "granular dispense ended before it could be killed";
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(seen.running && seen.trials >= 2) << "no trial committed within 45 s";
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);

  std::int64_t crashed_id = 0;
  std::size_t trials_after_kill = 0;
  {
    TrialStore s(store);  // runs SQLite's integrity check; throws CellFault if it fails
    trials_after_kill = s.all_trials().size();
    EXPECT_GE(trials_after_kill, seen.trials) << "a committed trial was lost";
    const auto unfinished = s.unfinished_dispenses();
    ASSERT_EQ(unfinished.size(), 1u);
    crashed_id = unfinished.front().id;
    for (const auto& t : s.all_trials()) {
      ASSERT_TRUE(t.dispense_id.has_value());
      EXPECT_EQ(*t.dispense_id, crashed_id);
    }
  }
  // Recovery as the next start of the host does it, on a fresh simulated cell.
  TrialStore s(store);
  granular::supervisor::SimulatedCellOptions options;
  options.container_mg = 1500;
  options.seed = 3;
  granular::cell::SimulatedCell cell(granular::supervisor::builtin_simulated_cell(), options);
  granular::supervisor::Supervisor supervisor(cell.clock(), cell.config(), cell.ports(), s);
  EXPECT_EQ(supervisor.recover_unfinished(), 1);
  EXPECT_TRUE(s.unfinished_dispenses().empty());
  const auto record = s.dispense(crashed_id);
  ASSERT_TRUE(record);
  EXPECT_EQ(record->state, DispenseState::recovered);
  EXPECT_NE(record->message.find("recovered"), std::string::npos);
  EXPECT_EQ(s.all_trials().size(), trials_after_kill);
  EXPECT_NO_THROW(TrialStore{store});  // integrity check again after the recovery's writes
  std::error_code ec;
  fs::remove_all(dir, ec);
}
