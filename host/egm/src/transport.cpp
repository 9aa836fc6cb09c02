#include "granular/egm/transport.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <stdexcept>
#include <system_error>

namespace granular::egm {

UdpTransport::UdpTransport(const std::string& bind_address, std::uint16_t port) {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "EGM UDP socket");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  if (::inet_pton(AF_INET, bind_address.c_str(), &a.sin_addr) != 1) {
    ::close(fd_);
    throw std::system_error(EINVAL, std::generic_category(),
                            "EGM UDP: bad bind address " + bind_address);
  }
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int e = errno;
    ::close(fd_);
    throw std::system_error(e, std::generic_category(),
                            "EGM UDP: bind " + bind_address + ":" + std::to_string(port));
  }
  socklen_t len = sizeof a;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
  local_ = {bind_address, ntohs(a.sin_port)};
}

UdpTransport::~UdpTransport() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpTransport::send(std::string_view bytes, const Endpoint& to) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(to.port);
  if (::inet_pton(AF_INET, to.address.c_str(), &a.sin_addr) != 1) return false;
  return ::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&a),
                  sizeof a) == static_cast<ssize_t>(bytes.size());
}

std::optional<Datagram> UdpTransport::receive() {
  char buf[2048];
  sockaddr_in from{};
  socklen_t len = sizeof from;
  const ssize_t n = ::recvfrom(fd_, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&from), &len);
  if (n < 0) return std::nullopt;
  char addr[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &from.sin_addr, addr, sizeof addr);
  return Datagram{std::string(buf, static_cast<std::size_t>(n)),
                  Endpoint{addr, ntohs(from.sin_port)}};
}

struct InMemoryNetwork::State {
  std::map<std::string, std::deque<Datagram>> queues;  // by Endpoint::str()
};

namespace {
class InMemoryEndpoint final : public EgmTransport {
 public:
  InMemoryEndpoint(std::shared_ptr<InMemoryNetwork::State> s, Endpoint me)
      : state_(std::move(s)), me_(std::move(me)) {}
  ~InMemoryEndpoint() override { state_->queues.erase(me_.str()); }
  InMemoryEndpoint(const InMemoryEndpoint&) = delete;
  InMemoryEndpoint& operator=(const InMemoryEndpoint&) = delete;
  bool send(std::string_view bytes, const Endpoint& to) override {
    auto it = state_->queues.find(to.str());
    if (it != state_->queues.end()) it->second.push_back(Datagram{std::string(bytes), me_});
    return true;
  }
  std::optional<Datagram> receive() override {
    auto& q = state_->queues[me_.str()];
    if (q.empty()) return std::nullopt;
    Datagram d = std::move(q.front());
    q.pop_front();
    return d;
  }
  [[nodiscard]] Endpoint local() const override { return me_; }

 private:
  std::shared_ptr<InMemoryNetwork::State> state_;
  Endpoint me_;
};
}  // namespace

InMemoryNetwork::InMemoryNetwork() : state_(std::make_shared<State>()) {}

std::unique_ptr<EgmTransport> InMemoryNetwork::endpoint(const Endpoint& address) {
  if (state_->queues.count(address.str()))
    throw std::invalid_argument("in-memory EGM address taken: " + address.str());
  state_->queues[address.str()];
  return std::make_unique<InMemoryEndpoint>(state_, address);
}

}  // namespace granular::egm
