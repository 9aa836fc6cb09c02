#pragma once
// A client of a laboratory balance that speaks MT-SICS (docs/reference/mt-sics.md) over a
// Transport (serial or TCP).
//
// connect() resets the balance (`@`, which also stops a repeating command) and identifies it
// (`I2` model and capacity, `I4` serial number). Weights: `S` (stable), `SI` (immediate),
// `SIR` (streaming). `Z` zero, `T` tare, `TAC` clear the tare. Every weight is converted to
// mg (the balance's host unit must be g or mg).
//
// No reading is ever invented: a line that does not parse is counted (garbled_lines()) and
// skipped; an answer that belongs to another command is counted (unexpected_lines()) and
// skipped. A broken link or a balance that stays silent past the timeout is reconnected
// (`reconnect_attempts` times, the same serial number must answer), then the command is sent
// again; after that it is a BalanceFault of kind `link` or `silent`.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "granular/balance/protocol.hpp"
#include "granular/balance/transport.hpp"
#include "granular/common/clock.hpp"
#include "granular/common/errors.hpp"

namespace granular::balance {

enum class FaultKind {
  overload,        ///< `S +`: more than the capacity on the pan
  underload,       ///< `S -`: the pan is missing or the zero is far off
  wrong_unit,      ///< a weight in a unit other than g or mg
  silent,          ///< no answer within the timeout, also after reconnecting
  link,            ///< the link broke and could not be re-opened
  not_executable,  ///< `S I`, `Z I`, `T I`: not possible now (no stability, busy)
  out_of_range,    ///< `Z +`/`Z -`, `T +`/`T -`
  refused,         ///< `ES`, `ET`, `EL`: the balance refused the command
  identity,        ///< connect or reconnect found no, or another, balance
};

/// A fault of the balance or its link (exit 1 in the CLI, like every CellFault).
class BalanceFault : public CellFault {
 public:
  BalanceFault(FaultKind kind, const std::string& message) : CellFault(message), kind_(kind) {}
  [[nodiscard]] FaultKind kind() const { return kind_; }

 private:
  FaultKind kind_;
};

struct Identity {
  std::string serial;       ///< from I4 (and the answer to @)
  std::string model;        ///< from I2: the balance type
  double capacity_g = 0.0;  ///< from I2: the capacity, converted to g
};

struct Reading {
  Nanoseconds t{0};    ///< when the line arrived, on the client's clock
  double mass_mg = 0;  ///< the net weight on the pan
  bool stable = false;
};

struct ClientSettings {
  int connect_timeout_ms = 2000;   ///< TCP connect
  int response_timeout_ms = 1000;  ///< an answer to a command; the gap between SIR lines
  int stable_timeout_ms = 10000;   ///< `S` (the balance waits for stability itself)
  int reconnect_attempts = 2;      ///< after a broken link or silence, before a fault
  int reconnect_backoff_ms = 100;  ///< pause before each reconnect
};

class MtSicsClient {
 public:
  using Connector = std::function<std::unique_ptr<Transport>()>;

  /// A client of the balance at `endpoint`. Nothing is opened until connect().
  MtSicsClient(Clock& clock, const Endpoint& endpoint, ClientSettings settings = {});
  /// A client over links that `connector` opens (for tests and other transports).
  MtSicsClient(Clock& clock, Connector connector, std::string description,
               ClientSettings settings = {});

  /// Opens the link, resets the balance and reads its identity. Throws BalanceFault (or
  /// LinkError when the link cannot be opened at all).
  void connect();
  [[nodiscard]] const Identity& identity() const { return identity_; }
  [[nodiscard]] const std::string& description() const { return description_; }

  /// `S`: waits for the balance's stable weight. Throws BalanceFault (overload, underload,
  /// not_executable on `S I`, wrong_unit, silent).
  Reading read_stable();
  /// `SI`: the weight now, stable or dynamic.
  Reading read_immediate();
  /// `SIR`: the balance sends a weight at its update rate until stop_streaming().
  void start_streaming();
  /// The next streamed weight. `S I` lines (busy) are skipped. On silence or a broken link
  /// it reconnects and sends `SIR` again. Throws BalanceFault like read_immediate().
  Reading next_streamed();
  /// `@`: stops the stream.
  void stop_streaming();
  [[nodiscard]] bool streaming() const { return streaming_; }

  /// `Z`: zero. Throws BalanceFault (not_executable, out_of_range, refused).
  void zero();
  /// `T`: tare; returns the tare weight, mg.
  double tare();
  /// `TAC`: clears the tare.
  void clear_tare();

  /// Lines that did not parse (or were longer than the bound), skipped.
  [[nodiscard]] std::uint64_t garbled_lines() const;
  /// Well-formed lines that did not answer the command (stale stream lines), skipped.
  [[nodiscard]] std::uint64_t unexpected_lines() const { return unexpected_; }
  /// Successful reconnects.
  [[nodiscard]] int reconnects() const { return reconnects_; }

 private:
  /// Reads until a well-formed line arrives or `deadline` passes.
  std::optional<Response> next_response(Nanoseconds deadline);
  /// Sends `command` and returns the first answer whose command is `answer` (or an E*
  /// error), within `timeout_ms`; reconnects on silence or a broken link.
  Response transact(const std::string& command, const std::string& answer, int timeout_ms);
  /// One attempt of transact: nullopt on silence; LinkError propagates.
  std::optional<Response> try_transact(const std::string& command, const std::string& answer,
                                       int timeout_ms);
  void open_and_reset();
  void reconnect(const std::string& why);
  Reading to_reading(const Response& r, Nanoseconds t, const char* what) const;
  [[noreturn]] void fail_on(const Response& r, const std::string& command) const;

  Clock& clock_;
  Connector connector_;
  std::string description_;
  ClientSettings settings_;
  std::unique_ptr<Transport> link_;
  LineSplitter lines_;
  Identity identity_;
  bool streaming_ = false;
  std::uint64_t garbled_ = 0;
  std::uint64_t unexpected_ = 0;
  int reconnects_ = 0;
};

}  // namespace granular::balance
