#include "granular/can/bus_factory.hpp"

#include <charconv>
#include <map>
#include <mutex>
#include <stdexcept>

#include "granular/can/in_memory_bus.hpp"
#include "granular/can/socketcan_bus.hpp"
#include "granular/can/udp_can_bus.hpp"
#include "granular/common/errors.hpp"

namespace granular::can {
namespace {

unsigned parse_unsigned(const std::string& text, unsigned max, const std::string& what,
                        const std::string& uri) {
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc{} || end != text.data() + text.size() || text.empty() || value > max)
    throw UsageError("CAN bus '" + uri + "': " + what + " '" + text + "' is not a number in 0.." +
                     std::to_string(max));
  return value;
}

std::shared_ptr<InMemoryHub> named_hub(const std::string& name) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<InMemoryHub>> hubs;
  std::lock_guard lock(mutex);
  auto& hub = hubs[name];
  if (!hub) hub = InMemoryHub::create("mem:" + name);
  return hub;
}

}  // namespace

std::unique_ptr<CanBus> open_bus(const std::string& uri) {
  const auto colon = uri.find(':');
  if (colon == std::string::npos)
    throw UsageError("CAN bus '" + uri +
                     "': expected mem:NAME, udp:ADDRESS:PORT_BASE or socketcan:IFACE");
  const std::string scheme = uri.substr(0, colon);
  const std::string rest = uri.substr(colon + 1);
  if (scheme == "mem") {
    if (rest.empty()) throw UsageError("CAN bus '" + uri + "': mem: needs a name");
    return named_hub(rest)->endpoint();
  }
  if (scheme == "socketcan") {
    if (rest.empty()) throw UsageError("CAN bus '" + uri + "': socketcan: needs an interface");
    try {
      return std::make_unique<SocketCanBus>(rest);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("CAN bus '") + uri + "': " + e.what());
    }
  }
  if (scheme == "udp") {
    const auto c1 = rest.find(':');
    if (c1 == std::string::npos)
      throw UsageError("CAN bus '" + uri + "': expected udp:ADDRESS:PORT_BASE[:SLOTS]");
    const std::string address = rest.substr(0, c1);
    std::string port_text = rest.substr(c1 + 1);
    unsigned slots = UdpCanBus::kDefaultSlots;
    const auto c2 = port_text.find(':');
    if (c2 != std::string::npos) {
      slots = parse_unsigned(port_text.substr(c2 + 1), 64, "slot count", uri);
      port_text = port_text.substr(0, c2);
    }
    const unsigned port = parse_unsigned(port_text, 65535, "port base", uri);
    try {
      return std::make_unique<UdpCanBus>(address, static_cast<std::uint16_t>(port), slots);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("CAN bus '") + uri + "': " + e.what());
    }
  }
  throw UsageError("CAN bus '" + uri + "': unknown transport '" + scheme +
                   "' (use mem:, udp: or socketcan:)");
}

}  // namespace granular::can
