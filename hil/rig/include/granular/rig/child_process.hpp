#pragma once
// A child process that cannot outlive its owner: the rig launcher and the HIL tests start the
// rig with it so that no process is left behind, even when a test fails or crashes.
//
// - The child runs in its own process group (pgid = its pid); terminate() signals the whole
//   group, so anything the child starts goes too.
// - With die_with_parent (the default) the child gets PR_SET_PDEATHSIG(SIGKILL): when the
//   thread that started it dies (a crashed test, a killed launcher), the kernel kills it.
//   (Linux delivers it when the *thread* that forked exits, and only to the direct child,
//   not to processes the child forks: start children from a thread that lives as long as
//   they should; the rig's processes start no children of their own.)
// - The destructor terminates the group (SIGTERM, then SIGKILL after the grace period).
#include <sys/types.h>
#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace granular::rig {

struct ChildOptions {
  /// Kill the child when the starting thread dies (PR_SET_PDEATHSIG). Off for a detached rig.
  bool die_with_parent = true;
  /// Start a new session (setsid) instead of only a new process group: for a detached rig
  /// that must survive the terminal that started it.
  bool new_session = false;
  /// File that receives the child's stdout and stderr (created/truncated); empty: inherit.
  std::string log_path;
  /// The child's standard input: this descriptor (the read end of a pipe, say); -1: /dev/null.
  int stdin_fd = -1;
};

class ChildProcess {
 public:
  /// Starts argv[0] (a path; not searched in PATH) with the arguments argv[1..].
  /// Throws std::invalid_argument for an empty argv, std::system_error when fork fails, and
  /// std::runtime_error when the program cannot be executed (reported back from the child).
  ChildProcess(const std::vector<std::string>& argv, const ChildOptions& options = {});
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ChildProcess(ChildProcess&& other) noexcept;
  ChildProcess& operator=(ChildProcess&& other) noexcept;
  /// Terminates the process group (see terminate()) if still running.
  ~ChildProcess();

  [[nodiscard]] pid_t pid() const { return pid_; }
  /// True while the child has not exited (reaps it when it has).
  [[nodiscard]] bool running();
  /// Exit status once exited: the exit code, or 128 + signal number when killed.
  [[nodiscard]] std::optional<int> exit_status() const { return status_; }
  /// Sends SIGTERM to the group, waits up to `grace` for the child to exit, then SIGKILLs
  /// the group; always reaps the child and finally SIGKILLs any member left in the group.
  /// Returns the exit status. Idempotent.
  int terminate(std::chrono::milliseconds grace = std::chrono::milliseconds(3000));
  /// Forgets the child without stopping it (for a detached rig). Returns its pid.
  pid_t release();

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
};

/// True when a live (non-zombie) process is still a member of process group `pgid`.
[[nodiscard]] bool process_group_alive(pid_t pgid);

}  // namespace granular::rig
