#pragma once
// EGM datagram transports: UDP (production, HIL rig) and in-memory (in-process cell, tests).
// A transport only moves bytes; what to reply is the protocol's business (protocol.hpp).
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace granular::egm {

/// An IPv4 address (dotted, or any name for in-memory endpoints) and a port.
struct Endpoint {
  std::string address;
  std::uint16_t port = 0;
  bool operator==(const Endpoint&) const = default;
  [[nodiscard]] std::string str() const { return address + ":" + std::to_string(port); }
};

struct Datagram {
  std::string bytes;
  Endpoint from;
};

class EgmTransport {
 public:
  virtual ~EgmTransport() = default;
  /// Sends one datagram; false if it could not be handed to the network.
  virtual bool send(std::string_view bytes, const Endpoint& to) = 0;
  /// The next received datagram, or nullopt at once when none is waiting (non-blocking).
  virtual std::optional<Datagram> receive() = 0;
  [[nodiscard]] virtual Endpoint local() const = 0;
};

/// UDP socket bound to address:port (port 0: an ephemeral port, see local()). Throws
/// std::system_error if the socket cannot be created or bound.
class UdpTransport final : public EgmTransport {
 public:
  UdpTransport(const std::string& bind_address, std::uint16_t port);
  ~UdpTransport() override;
  UdpTransport(const UdpTransport&) = delete;
  UdpTransport& operator=(const UdpTransport&) = delete;
  bool send(std::string_view bytes, const Endpoint& to) override;
  std::optional<Datagram> receive() override;
  [[nodiscard]] Endpoint local() const override { return local_; }

 private:
  int fd_ = -1;
  Endpoint local_;
};

/// Same-process datagram network: endpoints by address; a datagram to an address nobody
/// holds is lost. Deterministic, unbounded queues. Not thread-safe.
class InMemoryNetwork {
 public:
  InMemoryNetwork();
  /// A transport with the given address. Throws std::invalid_argument if it is taken.
  [[nodiscard]] std::unique_ptr<EgmTransport> endpoint(const Endpoint& address);

  struct State;

 private:
  std::shared_ptr<State> state_;
};

}  // namespace granular::egm
