#pragma once
// The CAN node: the shared protocol (shared/PROTOCOL.md) on top of the Application.
// Reactive like the application: on_frame() for each received frame, poll() from the main
// loop (at least every millisecond, or at next_deadline_us()).
//
// - Every command addressed to this node that decodes is answered by exactly one Ack
//   (after its report, if it has one). Tare, Zero and Calibrate wait (in poll) for a stable
//   reading over a whole stability window that starts after the command arrived (so a mass
//   placed just before is not missed), at most kSettlingTimeoutUs, then ack ok or
//   not_stable; a second one meanwhile is answered busy.
// - A frame for this node that fails to decode (wrong length, a field out of range) is
//   counted (can_malformed) and answered with an Ack carrying the decode result; frames
//   with an unknown function code, or a board-to-host message, are counted (can_unknown)
//   and dropped, never acted on. Frames for other nodes are ignored.
// - BoardHeartbeat every 100 ms from start(); ScaleTelemetry + ScaleSettled every
//   telemetry period (default 10 ms = 100 Hz); one Emergency per raised fault.
// - Bus-off: counted, and recovery is requested after kBusOffHoldOffUs; when the bus is
//   back, can_bus_off is raised (its emergency goes out then) and resolved.
// - Raw sample batches (RawSamplesRequest): ack at once, then header + data frames, a few
//   per poll so the transmit queue is never flooded.
#include <cstdint>

#include "granular/firmware/application.hpp"
#include "granular/protocol/can_frame.hpp"
#include "granular/protocol/descriptors.hpp"

namespace granular::firmware {

/// Firmware version reported in Identity.
inline constexpr std::uint8_t kFirmwareVersionMajor = 0;
inline constexpr std::uint8_t kFirmwareVersionMinor =
    2;  ///< 2: calibration date, pan dynamics over CAN
inline constexpr std::uint8_t kFirmwareVersionPatch = 0;

class CanNode {
 public:
  static constexpr std::uint32_t kBusOffHoldOffUs = 10'000;
  static constexpr std::uint32_t kHeartbeatPeriodUs = 100'000;
  static constexpr std::uint32_t kSettlingTimeoutUs = 2'900'000;  ///< < protocol's 3 s
  static constexpr std::uint8_t kDefaultTelemetryPeriodMs = 10;
  static constexpr int kRawFramesPerPoll = 4;

  /// Both must outlive the node.
  CanNode(Application& application, CanTransmitter& can);

  /// Starts the periodic frames (first heartbeat at once).
  void start(std::uint64_t now_us);
  /// One received frame (see the header comment). O(signals); no allocation.
  void on_frame(const protocol::CanFrame& frame, std::uint64_t now_us);
  /// Pending acks, emergencies, heartbeat, telemetry, raw batches, bus-off handling.
  void poll(std::uint64_t now_us);
  /// Earliest time poll() has something to do.
  [[nodiscard]] std::uint64_t next_deadline_us() const;

  [[nodiscard]] std::uint8_t telemetry_period_ms() const { return telemetry_period_ms_; }

 private:
  struct Pending {
    protocol::MessageKind kind = protocol::MessageKind::tare;
    std::uint8_t sequence = 0;
    std::uint8_t point = 0;
    float reference_mg = 0.0F;
    std::uint64_t deadline_us = 0;
    std::uint64_t not_before_us = 0;  ///< a whole stability window after the command
    bool active = false;
  };
  template <typename M>
  void handle(const M& message, std::uint64_t now_us);
  bool send_frame(const protocol::CanFrame& frame);
  template <typename M>
  void send(const M& message);
  void ack(protocol::MessageKind kind, std::uint8_t sequence, protocol::Result result,
           std::int32_t detail = 0);
  void send_filter_config(std::uint8_t sequence);
  void send_telemetry(std::uint64_t now_us);
  void send_heartbeat(std::uint64_t now_us);
  void poll_pending(std::uint64_t now_us);
  void poll_raw();
  void poll_bus(std::uint64_t now_us);
  [[nodiscard]] protocol::Result pulse_result(PulseResult r) const;
  [[nodiscard]] std::uint16_t uptime_ms16(std::uint64_t now_us) const;

  Application& app_;
  CanTransmitter& can_;
  std::uint64_t start_us_ = 0;
  std::uint64_t now_us_ = 0;
  std::uint64_t next_heartbeat_us_ = 0;
  std::uint64_t next_telemetry_us_ = 0;
  std::uint8_t telemetry_period_ms_ = kDefaultTelemetryPeriodMs;
  std::uint8_t telemetry_sequence_ = 0;
  std::uint16_t filter_window_samples_ = 200;
  std::uint16_t filter_band_ug_ = 80;
  std::uint16_t filter_hold_ms_ = 0;
  Pending pending_{};
  bool raw_header_sent_ = false;
  std::uint16_t raw_next_index_ = 0;
  bool started_ = false;
  bool was_bus_off_ = false;
  std::uint64_t bus_off_since_us_ = 0;
  bool recovery_requested_ = false;
};

}  // namespace granular::firmware
