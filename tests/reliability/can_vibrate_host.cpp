// reliability_can_vibrate_host: a minimal host process for the rig's silent-host test.
// Connects the host's EndEffectorClient to the board on CAN_URI (node NODE), enables the
// actuators, starts continuous vibration at DUTY with a long timeout (TIMEOUT_S), prints
// "vibrating" and then only keeps its heartbeat going (in its clock) until killed. A test
// SIGKILLs it: the board must stop the motor on its own (the host-heartbeat failsafe).
#include <cstdio>
#include <string>

#include "granular/can/bus_factory.hpp"
#include "granular/common/clock.hpp"
#include "granular/endeffector/end_effector_client.hpp"

int main(int argc, char** argv) {
  using namespace granular;
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s CAN_URI NODE DUTY TIMEOUT_S\n", argv[0]);
    return 2;
  }
  try {
    SteadyClock clock;
    auto bus = can::open_bus(argv[1]);
    endeffector::EndEffectorClient client(clock, *bus,
                                          static_cast<std::uint8_t>(std::stoi(argv[2])));
    (void)client.connect();
    std::printf("connected\n");
    client.set_actuators_enabled(true);
    clock.sleep_for(std::chrono::milliseconds(300));  // the board takes the enabling heartbeat
    const auto r =
        client.vibrate_continuous(std::stod(argv[3]), std::chrono::seconds(std::stoi(argv[4])));
    if (!r.ok()) {
      std::printf("vibrate refused: %s\n", r.message.c_str());
      return 1;
    }
    std::printf("vibrating\n");
    std::fflush(stdout);
    for (;;) clock.sleep_for(std::chrono::milliseconds(50));
  } catch (const std::exception& e) {
    std::printf("host failed: %s\n", e.what());
    return 1;
  }
}
