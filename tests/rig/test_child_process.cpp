// ChildProcess: the rig's processes never outlive their owner (label hil).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>
#include <csignal>
#include <cstdio>

#include <filesystem>
#include <fstream>
#include <string>

#include "granular/common/clock.hpp"
#include "granular/rig/child_process.hpp"

namespace granular::rig {
namespace {

bool wait_until_gone(pid_t pgid, std::chrono::milliseconds timeout) {
  SteadyClock clock;
  const auto deadline = clock.now() + timeout;
  while (process_group_alive(pgid)) {
    if (clock.now() > deadline) return false;
    clock.sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

TEST(ChildProcess, TerminateStopsTheWholeProcessGroup) {
  // The shell starts a grandchild in the same group; terminate() must take both.
  ChildProcess child({"/bin/sh", "-c", "sleep 60 & sleep 60"});
  const pid_t pgid = child.pid();
  ASSERT_GT(pgid, 0);
  EXPECT_TRUE(child.running());
  EXPECT_EQ(getpgid(pgid), pgid) << "the child leads its own process group";
  const int status = child.terminate(std::chrono::milliseconds(2000));
  EXPECT_EQ(status, 128 + SIGTERM);
  EXPECT_TRUE(wait_until_gone(pgid, std::chrono::milliseconds(2000)));
}

TEST(ChildProcess, ReportsTheExitStatusOfAProgramThatEnds) {
  ChildProcess child({"/bin/sh", "-c", "exit 7"});
  SteadyClock clock;
  const auto deadline = clock.now() + std::chrono::seconds(5);
  while (child.running() && clock.now() < deadline) clock.sleep_for(std::chrono::milliseconds(2));
  ASSERT_FALSE(child.running());
  EXPECT_EQ(child.exit_status(), 7);
}

TEST(ChildProcess, DestructorLeavesNoProcessBehind) {
  pid_t pgid = 0;
  {
    ChildProcess child({"/bin/sh", "-c", "sleep 60 & sleep 60"});
    pgid = child.pid();
  }
  EXPECT_TRUE(wait_until_gone(pgid, std::chrono::milliseconds(2000)));
}

TEST(ChildProcess, ProgramThatCannotRunIsAnError) {
  EXPECT_THROW(ChildProcess({"/nonexistent/program"}), std::runtime_error);
  EXPECT_THROW(ChildProcess(std::vector<std::string>{}), std::invalid_argument);
}

TEST(ChildProcess, LogFileReceivesOutput) {
  const auto log = std::filesystem::temp_directory_path() /
                   ("granular-child-" + std::to_string(getpid()) + ".log");
  {
    ChildProcess child({"/bin/sh", "-c", "echo hello-from-child"}, {true, false, log.string()});
    SteadyClock clock;
    const auto deadline = clock.now() + std::chrono::seconds(5);
    while (child.running() && clock.now() < deadline) clock.sleep_for(std::chrono::milliseconds(2));
  }
  std::ifstream f(log);
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line, "hello-from-child");
  std::filesystem::remove(log);
}

TEST(ChildProcess, ChildDiesWhenItsOwnerIsKilled) {
  // A stand-in launcher starts a child, reports its pid and is then SIGKILLed (no
  // destructor runs): PR_SET_PDEATHSIG must take the child down with it.
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t launcher = fork();
  ASSERT_GE(launcher, 0);
  if (launcher == 0) {
    close(fds[0]);
    try {
      // The rig's processes are direct children (PR_SET_PDEATHSIG reaches only those).
      ChildProcess child({"/bin/sleep", "60"});
      const pid_t pid = child.pid();
      (void)!write(fds[1], &pid, sizeof pid);
      child.release();  // no cleanup from here: only the kernel can stop it now
      pause();
    } catch (...) {
    }
    _exit(1);
  }
  close(fds[1]);
  pid_t grandchild = 0;
  ASSERT_EQ(read(fds[0], &grandchild, sizeof grandchild), static_cast<ssize_t>(sizeof grandchild));
  close(fds[0]);
  ASSERT_TRUE(process_group_alive(grandchild));
  kill(launcher, SIGKILL);
  waitpid(launcher, nullptr, 0);
  EXPECT_TRUE(wait_until_gone(grandchild, std::chrono::milliseconds(3000)))
      << "the rig process outlived its killed launcher";
}

}  // namespace
}  // namespace granular::rig
