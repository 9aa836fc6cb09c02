#pragma once
// A simulated laboratory balance that speaks MT-SICS (docs/reference/mt-sics.md), for the rig
// and for tests of the host's client (host/balance).
//
// It weighs what a callback says is on the pan (mg), at a configurable update rate, shown at
// 0.1 mg readability, and serves it on a pseudo-terminal (posix_openpt: a serial port as a
// USB-serial adapter would give one) and on TCP (127.0.0.1), on a thread of its own. Its
// stability flag is a balance's: stable once every load sample of the last `settle_ms` lies
// within `stable_band_mg`.
//
// Commands, answered as a balance would: `@` (stops repeating, cancels what waits, answers
// `I4 A "<serial>"`), `I2` (`I2 A "<model> <capacity> g"`), `I4`, `S` (waits for stability
// up to `stable_timeout_ms`, then `S S`, else `S I`), `SI` (`S S` or `S D` at once), `SIR`
// (SI at every update until another command), `Z` (zero when stable: `Z A`, else `Z I`),
// `T` (tare when stable: `T S <tare> g`, else `T I`), `TAC` (`TAC A`); anything else `ES`.
// Over the capacity every weight answer is `S +`; with less than `underload_below_mg` on
// the pan (gross) `S -`. Weights, zero and tare are answered from the next measurement on
// (at most one update later), as a balance does.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>

namespace granular::balance_sim {

struct SimulatedBalanceSettings {
  /// The load on the pan now, mg (gross: container and material). Called from the balance's
  /// thread.
  std::function<double()> load_mg = [] { return 0.0; };
  double update_rate_hz = 20.0;  ///< readings per second (SIR and the stability detector)
  double readability_mg = 0.1;   ///< display resolution
  double stable_band_mg = 0.2;   ///< stable when the load stays within this band ...
  int settle_ms = 500;           ///< ... for this long
  int stable_timeout_ms = 3000;  ///< S, Z and T wait this long for stability
  double capacity_g = 220.0;
  double underload_below_mg = -1000.0;  ///< gross load under this: `S -` (no pan)
  std::string serial = "SIM0000001";
  std::string model = "GRANULAR-SIM";
  std::string unit = "g";  ///< the host unit: g or mg (any other is printed in g, labelled so)
};

class SimulatedBalance {
 public:
  explicit SimulatedBalance(SimulatedBalanceSettings settings);
  ~SimulatedBalance();
  SimulatedBalance(const SimulatedBalance&) = delete;
  SimulatedBalance& operator=(const SimulatedBalance&) = delete;

  /// Opens the pseudo-terminal; returns the path of its serial side (/dev/pts/N). Before
  /// start(). Throws std::runtime_error when the system has no pseudo-terminals.
  std::string open_pty();
  /// Listens on 127.0.0.1:`port` (0: any free port); returns the port. Before start().
  int listen_tcp(int port = 0);
  /// Starts serving on the balance's thread.
  void start();
  /// Stops serving and closes every connection (also done by the destructor).
  void stop();

  /// A balance that stops answering (and streaming) while true, for the client's tests.
  void set_silent(bool silent) { silent_ = silent; }
  /// Closes every TCP connection (a cable pulled), for the client's tests.
  void drop_connections() { drop_ = true; }
  /// Commands received, over all connections.
  [[nodiscard]] std::uint64_t commands_received() const { return commands_; }

 private:
  struct State;
  void run();

  SimulatedBalanceSettings settings_;
  std::unique_ptr<State> state_;
  std::thread thread_;
  std::atomic<bool> silent_{false};
  std::atomic<bool> drop_{false};
  std::atomic<std::uint64_t> commands_{0};
};

}  // namespace granular::balance_sim
