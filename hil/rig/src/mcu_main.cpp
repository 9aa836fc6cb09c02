// granular-rig-mcu: the rig's simulated MCU process. The real firmware application on the
// simulated board, in real time, on a CAN bus chosen by URI (udp:... here, socketcan:vcan0
// in the VM); its ADC samples the world's scale pan and its PWM drives the world's motor,
// both over the physics link. Optionally it damages the CAN frames on its own endpoint of
// the bus (--can-drop ... --can-bus-off-at-s; can_fault_plan.hpp) and logs what it did.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>

#include "granular/can/bus_factory.hpp"
#include "granular/common/errors.hpp"
#include "granular/firmware/calibration_store.hpp"
#include "granular/firmware/sim/simulated_board.hpp"
#include "granular/rig/can_fault_plan.hpp"
#include "granular/rig/endpoints.hpp"
#include "granular/rig/faulty_can_bus.hpp"
#include "granular/rig/world_link.hpp"
#include "process_main.hpp"

namespace {

/// The board's ADC: the world's scale sample at the same instant (board time mapped onto
/// world time), held when the world has none newer.
class LinkAdc final : public granular::firmware::sim::AdcSampleSource {
 public:
  LinkAdc(const granular::rig::WorldLink& link, const granular::rig::WorldTime& time,
          granular::Nanoseconds board_epoch)
      : link_(link), time_(time), board_epoch_(board_epoch) {}
  std::int32_t sample_counts(std::uint64_t t_us) override {
    const auto local = board_epoch_ + std::chrono::microseconds(t_us);
    if (const auto c = link_.adc_counts_at(time_.to_world(local))) last_ = *c;
    return last_;
  }

 private:
  const granular::rig::WorldLink& link_;
  const granular::rig::WorldTime& time_;
  granular::Nanoseconds board_epoch_;
  std::int32_t last_ = 0;
};

/// One line of counters, `key=value` separated by spaces (tests parse it): what the fault
/// injection did to the frames and what the firmware itself counted.
void log_fault_counters(const char* when, const granular::rig::FaultyCanBus& wire,
                        const granular::firmware::FaultCounters& fw, std::uint64_t bus_offs,
                        double bus_off_ms, std::uint64_t missed_bus_off) {
  std::fprintf(
      stderr,
      "mcu faults (%s): injected dropped=%llu truncated=%llu duplicated=%llu delayed=%llu "
      "bus_offs=%llu bus_off_ms=%.0f missed_while_bus_off=%llu; firmware can_malformed=%u "
      "can_unknown=%u can_bus_off=%u can_tx_dropped=%u heartbeat_timeouts=%u commands_refused=%u\n",
      when, static_cast<unsigned long long>(wire.dropped),
      static_cast<unsigned long long>(wire.truncated),
      static_cast<unsigned long long>(wire.duplicated),
      static_cast<unsigned long long>(wire.delayed), static_cast<unsigned long long>(bus_offs),
      bus_off_ms, static_cast<unsigned long long>(missed_bus_off), fw.can_malformed, fw.can_unknown,
      fw.can_bus_off, fw.can_tx_dropped, fw.heartbeat_timeouts, fw.commands_refused);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace granular;
  return rig::detail::run_process("granular-rig-mcu", [&] {
    CLI::App app{"granular-rig-mcu: the HIL rig's simulated MCU (started by granular rig up)"};
    std::string link_path, ready_path, can_uri;
    int node_id = 1;
    app.add_option("--link", link_path, "Physics link file of the world")->required();
    app.add_option("--ready-file", ready_path, "Written once the board serves")->required();
    app.add_option("--can", can_uri, "CAN bus URI (udp:127.0.0.1:PORT_BASE, socketcan:vcan0)")
        ->required();
    app.add_option("--node-id", node_id, "Board node id")->check(CLI::Range(1, 15));
    int board_serial = 1;
    app.add_option("--serial", board_serial, "Board serial number reported in Identity")
        ->check(CLI::Range(0, 4095));
    // The board's factory calibration for the pan it sits on (the launcher passes what the
    // world reports); without it the board boots uncalibrated (calibration_invalid).
    std::optional<double> offset_counts, gain_mg_per_count, pan_hz, pan_damping;
    app.add_option("--calibration-offset-counts", offset_counts,
                   "Calibrated zero of the pan, ADC counts");
    app.add_option("--calibration-gain-mg-per-count", gain_mg_per_count,
                   "Calibrated gain, mg per ADC count")
        ->check(CLI::PositiveNumber);
    app.add_option("--pan-natural-hz", pan_hz, "Identified natural frequency of the pan")
        ->check(CLI::PositiveNumber);
    app.add_option("--pan-damping", pan_damping, "Identified damping ratio of the pan")
        ->check(CLI::PositiveNumber);
    rig::CanFaultPlan plan;
    rig::add_can_fault_options(app, plan);
    CLI11_PARSE(app, argc, argv);
    try {
      plan.validate();
    } catch (const UsageError& e) {
      std::fprintf(stderr, "granular-rig-mcu: %s\n", e.what());
      return 2;
    }
    if (offset_counts.has_value() != gain_mg_per_count.has_value()) {
      throw std::invalid_argument(
          "--calibration-offset-counts and --calibration-gain-mg-per-count go together");
    }
    rig::detail::install_stop_signals();

    SteadyClock clock;
    auto link = rig::WorldLink::open(link_path, clock);
    rig::WorldTime world_time(link, clock);
    auto bus = can::open_bus(can_uri);
    // The board's endpoint, with the faults asked for (none: frames pass untouched).
    rig::FaultyCanBus wire(*bus, clock, plan.seed);
    wire.faults.drop = plan.drop;
    wire.faults.truncate = plan.truncate;
    wire.faults.duplicate = plan.duplicate;
    wire.faults.delay_probability = plan.delay;
    if (plan.delay > 0) {
      wire.faults.delay_min = std::chrono::milliseconds(1);
      wire.faults.delay_max = std::chrono::microseconds(std::llround(plan.delay_ms * 1000.0));
    }
    const Nanoseconds board_epoch = clock.now();
    LinkAdc adc(link, world_time, board_epoch);
    firmware::sim::SimulatedBoardOptions options;
    options.application.board_kind = protocol::BoardKind::simulated;
    options.application.board_serial = static_cast<std::uint16_t>(board_serial);
    firmware::sim::SimulatedBoard board(adc, static_cast<std::uint8_t>(node_id), options);
    if (offset_counts) {
      firmware::PersistentCalibration cal;
      cal.scale.offset_counts = static_cast<std::int32_t>(std::lround(*offset_counts));
      cal.scale.gain_mg_per_count = static_cast<float>(*gain_mg_per_count);
      if (pan_hz) cal.pan_natural_hz = static_cast<float>(*pan_hz);
      if (pan_damping) cal.pan_damping = static_cast<float>(*pan_damping);
      std::uint8_t page[firmware::kCalibrationPageBytes];
      firmware::encode_calibration(cal, page);
      auto& flash = board.flash_page();
      std::fill(flash.begin(), flash.end(), std::uint8_t{0xFF});
      std::copy(std::begin(page), std::end(page), flash.begin());
      board.reset(firmware::ResetCause::power_on);  // boots again and loads the page
      std::fprintf(stderr, "mcu calibrated: offset %d counts, gain %g mg/count\n",
                   cal.scale.offset_counts, static_cast<double>(cal.scale.gain_mg_per_count));
    }

    std::uint64_t frames_in = 0, frames_out = 0, send_failures = 0;
    // The planned bus-off (after the MCU serves), and how long the board really was off.
    std::optional<Nanoseconds> bus_off_at;
    std::uint64_t bus_offs = 0, missed_bus_off = 0;
    Nanoseconds off_since{0}, off_total{0};
    bool was_off = false;
    const auto seconds = [](Nanoseconds t) { return std::chrono::duration<double>(t).count(); };
    clock.schedule_periodic("mcu.board", std::chrono::milliseconds(1), [&](Nanoseconds now) {
      if (bus_off_at && now >= *bus_off_at) {
        bus_off_at.reset();
        board.force_bus_off(static_cast<std::uint32_t>(std::llround(plan.bus_off_s * 1e6)));
      }
      const auto board_us = static_cast<std::uint64_t>(
          std::chrono::duration_cast<std::chrono::microseconds>(now - board_epoch).count());
      board.run_until(board_us);
      if (board.bus_off() != was_off) {
        was_off = board.bus_off();
        if (was_off) {
          ++bus_offs;
          off_since = now;
          std::fprintf(stderr, "mcu at %.3f s: the board's CAN controller is bus-off\n",
                       seconds(now - board_epoch));
        } else {
          off_total += now - off_since;
          std::fprintf(stderr, "mcu at %.3f s: back on the bus after %.3f s bus-off\n",
                       seconds(now - board_epoch), seconds(now - off_since));
        }
      }
      while (auto frame = wire.receive()) {
        if (board.bus_off()) ++missed_bus_off;  // the controller receives nothing
        board.deliver(*frame);
        ++frames_in;
      }
      protocol::CanFrame out;
      while (board.pop_transmit(out)) {
        if (wire.send(out))
          ++frames_out;
        else
          ++send_failures;
      }
      link.publish_vibration_duty(board.pwm_duty());
    });
    const auto off_ms = [&] {
      return 1e3 * seconds(off_total + (was_off ? clock.now() - off_since : Nanoseconds{0}));
    };
    clock.schedule_periodic("mcu.log", std::chrono::seconds(5), [&](Nanoseconds) {
      std::fprintf(
          stderr, "mcu frames in %llu out %llu send failures %llu bus %s\n",
          static_cast<unsigned long long>(frames_in), static_cast<unsigned long long>(frames_out),
          static_cast<unsigned long long>(send_failures), can::to_string(bus->status().state));
      if (plan.any()) {
        log_fault_counters("so far", wire, board.application().faults(), bus_offs, off_ms(),
                           missed_bus_off);
      }
    });
    rig::write_ready_file(ready_path, {{"can", can_uri}, {"node_id", std::to_string(node_id)}});
    std::fprintf(stderr, "mcu serving on %s as node %d\n", can_uri.c_str(), node_id);
    if (plan.any()) {
      const auto args = plan.to_args();
      std::string text;
      for (const auto& a : args) text += " " + a;
      std::fprintf(stderr, "mcu injects CAN faults:%s\n", text.c_str());
    }
    if (plan.bus_off_at_s) {
      bus_off_at = clock.now() + std::chrono::microseconds(std::llround(*plan.bus_off_at_s * 1e6));
    }
    rig::detail::serve_until_stopped(clock);
    log_fault_counters("at stop", wire, board.application().faults(), bus_offs, off_ms(),
                       missed_bus_off);
    std::fprintf(stderr, "mcu stopping\n");
    return 0;
  });
}
