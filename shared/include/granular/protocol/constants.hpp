#pragma once
// Timing, identifier scheme and limits of the protocol. Freestanding.
#include <cstdint>

namespace granular::protocol {

/// Bit rates the protocol is designed for (sample point 87.5 %). The whole frame budget
/// (telemetry + settled at 100 Hz, heartbeats at 10 Hz) is about 6 % bus load at 500 kbit/s.
inline constexpr std::uint32_t kBitRateDefault_bit_per_s = 500'000;
inline constexpr std::uint32_t kBitRateFast_bit_per_s = 1'000'000;

/// Identifier scheme: id = (function_code << kNodeIdBits) | node_id.
inline constexpr unsigned kNodeIdBits = 4;
inline constexpr std::uint8_t kMaxNodeId = (1U << kNodeIdBits) - 1U;  ///< 15
inline constexpr std::uint8_t kMaxFunctionCode = 0x7F;
/// Node id of a board that has not been configured otherwise.
inline constexpr std::uint8_t kDefaultNodeId = 1;

/// The host sends its heartbeat every kHostHeartbeatPeriodMs. A board that has not received
/// an enabling host heartbeat for kHostHeartbeatTimeoutMs stops every actuator, enters
/// failsafe and sends an emergency frame (heartbeat_lost). The period is a quarter of the
/// timeout, so three heartbeats in a row may be lost on the bus before the board trips.
inline constexpr std::uint32_t kHostHeartbeatPeriodMs = 50;
inline constexpr std::uint32_t kHostHeartbeatTimeoutMs = 200;
/// The board sends its heartbeat every kBoardHeartbeatPeriodMs; the host declares the
/// board lost after kBoardHeartbeatTimeoutMs without one.
inline constexpr std::uint32_t kBoardHeartbeatPeriodMs = 100;
inline constexpr std::uint32_t kBoardHeartbeatTimeoutMs = 500;

/// A command's ack arrives within this time unless the command's own documentation says
/// otherwise (tare, zero and calibrate wait for a stable reading: kSettlingAckTimeoutMs).
inline constexpr std::uint32_t kAckTimeoutMs = 100;
inline constexpr std::uint32_t kSettlingAckTimeoutMs = 3000;

/// Continuous vibration must carry a timeout between 1 ms and this.
inline constexpr std::uint16_t kMaxContinuousTimeoutMs = 60'000;
/// Largest raw-sample batch one request may ask for.
inline constexpr std::uint16_t kMaxRawSamples = 1024;
/// Filter window limits (samples at the 1 kHz ADC rate).
inline constexpr std::uint16_t kMaxFilterWindowSamples = 1000;
/// Telemetry period: default (100 Hz) and limits.
inline constexpr std::uint8_t kDefaultTelemetryPeriodMs = 10;
inline constexpr std::uint8_t kMinTelemetryPeriodMs = 5;
inline constexpr std::uint8_t kMaxTelemetryPeriodMs = 250;
/// Two-point calibration reference mass limit (1000 g).
inline constexpr std::int32_t kMaxReferenceMass_ug = 1'000'000'000;
/// The pan's dynamics the settled-value estimator accepts: 0.1..50 Hz, damping 0.02..0.95.
inline constexpr std::uint16_t kMinPanNaturalCentiHz = 10;
inline constexpr std::uint16_t kMaxPanNaturalCentiHz = 5000;
inline constexpr std::uint16_t kMinPanDampingPermille = 20;
inline constexpr std::uint16_t kMaxPanDampingPermille = 950;

}  // namespace granular::protocol
