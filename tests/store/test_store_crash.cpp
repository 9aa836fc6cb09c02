// kill -9 while writing: every trial whose add_trial() had returned survives.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <set>
#include <string>

#include "common/scratch.hpp"
#include "granular/store/store.hpp"

namespace gs = granular::store;
namespace fs = std::filesystem;

TEST(TrialStoreCrash, KillNineLosesNoCommittedTrialAndLeavesTheDispenseRunning) {
  // The child is killed (SIGKILL) or leaves by _exit: only this process removes the scratch.
  const fs::path p = granular::testing::scratch_file("crash.sqlite");
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(fds[0]);
    gs::TrialStore store(p);
    gs::DispenseRecord req;
    req.cell = "sim";
    req.material = "silica";
    req.strategy = "gpr";
    req.target_mg = 77;
    const std::int64_t d = store.begin_dispense(req);
    if (::write(fds[1], &d, sizeof d) != sizeof d) ::_exit(3);
    for (int i = 0;; ++i) {
      gs::TrialRecord t{{.dispense_id = d, .cell = "sim", .material = "silica"},
                        gs::ShakeTrial{.tilt_deg = static_cast<double>(i), .removed_mg = 0.1}};
      const std::int64_t id = store.add_trial(t);
      if (::write(fds[1], &id, sizeof id) != sizeof id) ::_exit(3);
    }
  }
  ::close(fds[1]);
  std::int64_t dispense_id = 0;
  ASSERT_EQ(::read(fds[0], &dispense_id, sizeof dispense_id),
            static_cast<ssize_t>(sizeof dispense_id));
  std::set<std::int64_t> acknowledged;
  while (acknowledged.size() < 60) {
    std::int64_t id = 0;
    ASSERT_EQ(::read(fds[0], &id, sizeof id), static_cast<ssize_t>(sizeof id));
    acknowledged.insert(id);
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  ::close(fds[0]);

  gs::TrialStore store(p);
  std::set<std::int64_t> present;
  for (const auto& t : store.all_trials()) present.insert(t.id);
  for (std::int64_t id : acknowledged) EXPECT_TRUE(present.count(id)) << "lost trial " << id;
  const auto unfinished = store.unfinished_dispenses();
  ASSERT_EQ(unfinished.size(), 1u);
  EXPECT_EQ(unfinished[0].id, dispense_id);
  EXPECT_DOUBLE_EQ(unfinished[0].target_mg, 77.0);
}
