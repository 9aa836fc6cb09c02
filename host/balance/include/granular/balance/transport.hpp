#pragma once
// The byte link to a balance: a serial port (termios: RS-232 or USB serial) or TCP. One small
// interface so the client does not care which; no third-party serial library.
#include <cstddef>
#include <memory>
#include <string>

#include "granular/common/errors.hpp"

namespace granular::balance {

/// The link failed: it could not be opened, or it broke (closed by the peer, I/O error).
class LinkError : public CellFault {
 public:
  using CellFault::CellFault;
};

class Transport {
 public:
  virtual ~Transport() = default;
  /// Writes all of `bytes`. Throws LinkError when the link is broken.
  virtual void write(const std::string& bytes) = 0;
  /// Waits up to `timeout_ms` for bytes and returns what arrived (empty on timeout). Throws
  /// LinkError when the peer closed the link or it failed.
  virtual std::string read_some(int timeout_ms) = 0;
  /// What the link is, for messages: "tcp 127.0.0.1:4001", "serial /dev/ttyUSB0 9600".
  [[nodiscard]] virtual std::string describe() const = 0;
};

/// Where a balance is.
struct Endpoint {
  enum class Kind { serial, tcp };
  Kind kind = Kind::serial;
  std::string device;  ///< serial: the device path
  int baud = 9600;     ///< serial: one of the standard rates 1200..230400
  std::string host;    ///< tcp
  int port = 0;        ///< tcp: 1..65535

  [[nodiscard]] std::string describe() const;
};

/// "HOST:PORT" (the port 1..65535). Throws UsageError naming what is wrong.
[[nodiscard]] Endpoint parse_tcp_endpoint(const std::string& text);
/// A serial endpoint; throws UsageError for an empty path or a baud rate termios lacks.
[[nodiscard]] Endpoint serial_endpoint(const std::string& device, int baud);

/// Opens the serial port raw, 8N1, no flow control, at `baud`. Throws LinkError.
[[nodiscard]] std::unique_ptr<Transport> open_serial(const std::string& device, int baud);
/// Connects within `connect_timeout_ms`. Throws LinkError.
[[nodiscard]] std::unique_ptr<Transport> open_tcp(const std::string& host, int port,
                                                  int connect_timeout_ms);
/// Either of the above for `endpoint`.
[[nodiscard]] std::unique_ptr<Transport> open_transport(const Endpoint& endpoint,
                                                        int connect_timeout_ms);

}  // namespace granular::balance
