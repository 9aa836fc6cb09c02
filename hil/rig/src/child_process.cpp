#include "granular/rig/child_process.hpp"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>

#include "granular/common/clock.hpp"

namespace granular::rig {
namespace {

int decode_status(int raw) {
  if (WIFEXITED(raw)) return WEXITSTATUS(raw);
  if (WIFSIGNALED(raw)) return 128 + WTERMSIG(raw);
  return -1;
}

[[noreturn]] void child_fail(int report_fd, int err) {
  (void)!write(report_fd, &err, sizeof err);
  _exit(127);
}

}  // namespace

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const ChildOptions& options) {
  if (argv.empty() || argv.front().empty()) {
    throw std::invalid_argument("ChildProcess: empty command line");
  }
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);

  // A close-on-exec pipe carries an exec failure's errno back to the parent.
  int report[2];
  if (pipe2(report, O_CLOEXEC) != 0) {
    throw std::system_error(errno, std::generic_category(), "ChildProcess: pipe");
  }
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    const int err = errno;
    close(report[0]);
    close(report[1]);
    throw std::system_error(err, std::generic_category(), "ChildProcess: fork");
  }
  if (pid == 0) {
    close(report[0]);
    if (options.new_session) {
      if (setsid() < 0) child_fail(report[1], errno);
    } else if (setpgid(0, 0) != 0) {
      child_fail(report[1], errno);
    }
    if (options.die_with_parent) {
      if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0) child_fail(report[1], errno);
      if (getppid() != parent) _exit(126);  // the parent died before prctl took effect
    }
    if (!options.log_path.empty()) {
      const int fd = open(options.log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd < 0) child_fail(report[1], errno);
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    if (options.stdin_fd >= 0) {
      dup2(options.stdin_fd, STDIN_FILENO);
    } else if (const int null_fd = open("/dev/null", O_RDONLY); null_fd >= 0) {
      dup2(null_fd, STDIN_FILENO);
      close(null_fd);
    }
    signal(SIGPIPE, SIG_DFL);
    execv(args[0], args.data());
    child_fail(report[1], errno);
  }
  close(report[1]);
  if (!options.new_session) setpgid(pid, pid);  // also in the parent: no race with kill(-pid)
  int child_errno = 0;
  ssize_t n;
  do {
    n = read(report[0], &child_errno, sizeof child_errno);
  } while (n < 0 && errno == EINTR);
  close(report[0]);
  pid_ = pid;
  if (n == static_cast<ssize_t>(sizeof child_errno)) {
    int raw = 0;
    waitpid(pid, &raw, 0);
    pid_ = -1;
    throw std::runtime_error("ChildProcess: cannot start " + argv.front() + ": " +
                             std::strerror(child_errno));
  }
}

ChildProcess::ChildProcess(ChildProcess&& other) noexcept
    : pid_(std::exchange(other.pid_, -1)), status_(other.status_) {}

ChildProcess& ChildProcess::operator=(ChildProcess&& other) noexcept {
  if (this != &other) {
    if (pid_ > 0) terminate();
    pid_ = std::exchange(other.pid_, -1);
    status_ = other.status_;
  }
  return *this;
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0) terminate();
}

bool ChildProcess::running() {
  if (pid_ <= 0 || status_) return false;
  int raw = 0;
  const pid_t r = waitpid(pid_, &raw, WNOHANG);
  if (r == pid_) {
    status_ = decode_status(raw);
    return false;
  }
  return r == 0;
}

int ChildProcess::terminate(std::chrono::milliseconds grace) {
  if (pid_ <= 0) return status_.value_or(-1);
  if (running()) {
    kill(-pid_, SIGTERM);
    SteadyClock clock;
    const auto deadline = clock.now() + grace;
    while (running() && clock.now() < deadline) {
      clock.sleep_for(std::chrono::milliseconds(5));
    }
    if (running()) {
      kill(-pid_, SIGKILL);
      int raw = 0;
      while (waitpid(pid_, &raw, 0) < 0 && errno == EINTR) {
      }
      status_ = decode_status(raw);
    }
  }
  kill(-pid_, SIGKILL);  // anything the child left in its group
  pid_ = -1;
  return status_.value_or(-1);
}

pid_t ChildProcess::release() {
  return std::exchange(pid_, -1);
}

bool process_group_alive(pid_t pgid) {
  if (pgid <= 0) return false;
  if (kill(-pgid, 0) != 0 && errno != EPERM) return false;
  // kill() also succeeds for zombies (dead, not yet reaped, e.g. by a PID 1 that reaps
  // slowly): look for a member that is not a zombie.
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/proc", ec)) {
    const auto name = entry.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream f(entry.path() / "stat");
    std::string stat;
    if (!std::getline(f, stat)) continue;
    const auto close_paren = stat.rfind(')');
    if (close_paren == std::string::npos) continue;
    std::istringstream rest(stat.substr(close_paren + 1));
    char state = 0;
    long ppid = 0, pgrp = 0;
    rest >> state >> ppid >> pgrp;
    if (pgrp == pgid && state != 'Z' && state != 'X') return true;
  }
  return false;
}

}  // namespace granular::rig
