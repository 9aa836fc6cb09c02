#pragma once
// How the server stops the cell when an operator asks (POST /api/v1/stop): a small
// interface, so a cell with a safe stop of its own (motors off and the arm held by its
// controller) can plug that in; AbortAtSafePoint is what every cell has.
#include <atomic>
#include <string>

#include "granular/common/errors.hpp"
#include "granular/supervisor/ports.hpp"

namespace granular::server {

/// Thrown at a safe point of a job once a stop was requested; the job ends `aborted`.
class StopRequested : public CellFault {
 public:
  using CellFault::CellFault;
};

class CellStop {
 public:
  virtual ~CellStop() = default;
  /// On an HTTP thread: notes the request (never touches the cell). `why` for the record.
  virtual void request(const std::string& why) = 0;
  /// On the cell's thread, at each safe point of a running job (before every motion and
  /// vibration, and at each progress line): throws StopRequested if a stop is pending.
  virtual void check() = 0;
  /// On the cell's thread, after a job ended by a stop: brings the cell to its stopped
  /// state, then clears the request so that the next job may run.
  virtual void make_safe(supervisor::CellPorts ports) = 0;
  /// True while a stop is requested and not yet carried out.
  [[nodiscard]] virtual bool pending() const = 0;
};

/// The stop every cell has: the running job is aborted at its next safe point (between two
/// motions: the arm is never stopped mid-trajectory by the host), the vibration motor is
/// switched off, and the arm stays where the last motion left it. A job that has not
/// started is not affected (cancel it with DELETE).
class AbortAtSafePoint final : public CellStop {
 public:
  void request(const std::string& why) override;
  void check() override;
  void make_safe(supervisor::CellPorts ports) override;
  [[nodiscard]] bool pending() const override { return pending_.load(); }

 private:
  std::atomic<bool> pending_{false};
};

}  // namespace granular::server
