#pragma once
// The local control socket of a running `granular` that operates a cell (dispense, train,
// teach): a Unix-domain stream socket in the state directory, one per cell name. The
// process that binds it owns the cell; `granular stop --cell FILE` connects to it from
// another terminal and asks it to stop (as Ctrl-C would).
//
// Protocol: one request line, one answer line. Requests: `stop` (answer `ok stopping
// OPERATION`), `status` (answer `ok running OPERATION pid PID`). Anything else is answered
// `error unknown request "TEXT": the requests are stop and status`; a request longer
// than 256 bytes or without its newline within 1 s is answered with an error too.
#include <atomic>
#include <filesystem>
#include <string>
#include <thread>

namespace granular::cli {

/// The state directory: $GRANULAR_STATE_DIR when set, else $XDG_STATE_HOME/granular, else
/// ~/.local/state/granular (created when missing). Run logs and control sockets live here.
[[nodiscard]] std::filesystem::path state_directory();

/// The control socket's path for the cell `cell_name` (state_directory()/run/NAME.sock; a
/// name's characters other than letters, digits, '-', '_' and '.' become '_'). Throws
/// UsageError when the path is too long for a Unix socket.
[[nodiscard]] std::filesystem::path control_socket_path(const std::string& cell_name);

/// Serves the control socket while it lives (a thread of its own). Throws UsageError when
/// another live process already owns the cell (its socket answers); a socket file left by
/// a process that died is replaced.
class ControlSocket {
 public:
  ControlSocket(std::filesystem::path path, std::string operation);
  ~ControlSocket();
  ControlSocket(const ControlSocket&) = delete;
  ControlSocket& operator=(const ControlSocket&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  /// Requests answered so far (good and bad).
  [[nodiscard]] int requests() const { return requests_.load(); }

 private:
  void serve();
  void answer(int fd);
  std::filesystem::path path_;
  std::string operation_;
  int listen_fd_ = -1;
  std::atomic<bool> quit_{false};
  std::atomic<int> requests_{0};
  std::thread thread_;
};

/// Sends `request` (a line without its newline) to the socket at `path` and returns the
/// answer line. Throws CellFault when nothing listens there (no granular runs on the cell)
/// or it does not answer within 2 s.
[[nodiscard]] std::string control_request(const std::filesystem::path& path,
                                          const std::string& request);

}  // namespace granular::cli
