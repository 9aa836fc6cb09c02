#pragma once
// The physics link between the rig's processes: one shared-memory file through which the
// world process (the only owner of the World) and the device processes exchange what physics
// would carry, and nothing else:
//
//   robot process  -> world : the scoop's pose in the base frame (from the simulated joints)
//   MCU process    -> world : the vibration motor's PWM duty
//   world          -> MCU   : the load cell's raw ADC counts, one sample per millisecond
//   world          -> camera: a rendered BGR image of the source container, on request
//   a person       -> world : a test weight put on the scale pan (granular rig weight), as
//                             the hand that puts a calibration weight on a real pan
//
// Plus the world's truth (mass in source, scoop, target, lost) for tests and the oracle
// only, like World's truth accessors.
//
// The host never uses this link: it reaches the devices only over CAN, EGM/UDP and the
// camera folder. Every field is a lock-free std::atomic (the creator constructs them in the
// mapping); a multi-word value (pose, image) is published under a sequence counter (seqlock:
// odd while writing), so readers never use a torn value.
//
// Time: every process has its own SteadyClock; the world publishes its now() with each step,
// and a reader converts its own time to world time with the offset it measures on attach
// (error below one world step, about 1 ms).
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

#include "granular/common/clock.hpp"

namespace granular::rig {

inline constexpr std::uint32_t kWorldLinkMagic = 0x4752'4C4BU;  // "GRLK"
inline constexpr std::uint32_t kWorldLinkVersion = 3;
inline constexpr std::size_t kAdcRingSamples = 4096;  ///< 4 s of 1 kHz samples
inline constexpr int kMaxImageWidthPx = 1280;
inline constexpr int kMaxImageHeightPx = 960;

/// The scoop's pose in the base frame: rotation (row-major 3x3) and translation in mm.
struct PoseInBase {
  std::array<double, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, 3> translation_mm{0, 0, 0};
};

/// The shared layout. Only WorldLink touches it.
struct WorldLinkShared;

class WorldLink {
 public:
  /// Creates (or recreates) the link file at `path` (world process). Throws
  /// std::runtime_error when the file cannot be created or mapped.
  static WorldLink create(const std::filesystem::path& path);
  /// Opens an existing link (device processes), waiting up to `timeout` for the world to
  /// have created it. Throws std::runtime_error when it is missing, not a link, or of
  /// another version.
  static WorldLink open(const std::filesystem::path& path, Clock& clock,
                        Nanoseconds timeout = std::chrono::seconds(5));

  WorldLink(WorldLink&& other) noexcept;
  WorldLink& operator=(WorldLink&& other) noexcept;
  WorldLink(const WorldLink&) = delete;
  WorldLink& operator=(const WorldLink&) = delete;
  ~WorldLink();

  // ----- world side
  /// The world's time now (call every step).
  void publish_world_time(Nanoseconds world_now);
  /// Appends one ADC sample taken at world time t.
  void publish_adc_sample(Nanoseconds t, std::int32_t counts);
  /// Number of camera frames requested so far (the world renders when it exceeds the
  /// number of frames published).
  [[nodiscard]] std::uint64_t frames_requested() const;
  [[nodiscard]] std::uint64_t frames_published() const;
  /// Publishes a rendered CV_8UC3-style image (rows of width*3 bytes). Throws
  /// std::invalid_argument when it exceeds kMaxImageWidthPx x kMaxImageHeightPx.
  void publish_image(int width_px, int height_px, const std::uint8_t* bgr, Nanoseconds t);

  /// The world's truth (tests and the oracle only).
  struct Truth {
    double in_source_mg = 0, in_scoop_mg = 0, in_target_mg = 0, lost_mg = 0;
  };
  void publish_truth(const Truth& t);

  // ----- robot side
  void publish_scoop_pose(const PoseInBase& pose);
  // ----- MCU side
  void publish_vibration_duty(double duty_0_1);
  // ----- a person at the pan (granular rig weight)
  /// Puts a test weight of `mass_mg` on the scale pan (0: takes it off; negative: a hand
  /// bears that much of the pan's load, the rig's stand-in for lifting the material out).
  /// Throws std::invalid_argument unless -100000 <= mass_mg <= 100000.
  void set_test_weight_mg(double mass_mg);
  // ----- camera side
  /// Asks the world for a new frame; returns the number the frame will have.
  std::uint64_t request_frame();

  // ----- readers
  /// Latest world time published; nullopt before the first.
  [[nodiscard]] std::optional<Nanoseconds> world_time() const;
  /// The newest ADC sample taken at or before world time t, or the oldest one kept if all
  /// are newer; nullopt when no sample exists yet.
  [[nodiscard]] std::optional<std::int32_t> adc_counts_at(Nanoseconds t) const;
  /// The scoop pose last published (identity with the scoop at the origin before any).
  [[nodiscard]] PoseInBase scoop_pose() const;
  [[nodiscard]] bool scoop_pose_published() const;
  [[nodiscard]] double vibration_duty() const;
  /// The test weight on the pan, mg (0: none); the world adds it to the pan's load.
  [[nodiscard]] double test_weight_mg() const;
  /// The truth last published (tests and the oracle only; never the host's decisions).
  [[nodiscard]] Truth truth() const;
  /// Copies frame number >= `min_frame` if published: image bytes (BGR rows), size, time.
  /// Returns false if that frame is not there yet (or was overwritten while copying).
  bool read_image(std::uint64_t min_frame, std::vector<std::uint8_t>& bgr, int& width_px,
                  int& height_px) const;

 private:
  WorldLink(WorldLinkShared* shared, std::size_t size) : shared_(shared), size_(size) {}
  WorldLinkShared* shared_ = nullptr;
  std::size_t size_ = 0;
};

/// Maps a device process's own clock onto world time: offset measured on construction from
/// the world's latest published time (and re-measured by resync()).
class WorldTime {
 public:
  /// Throws std::runtime_error when the world has published no time within `timeout`.
  WorldTime(const WorldLink& link, Clock& clock, Nanoseconds timeout = std::chrono::seconds(5));
  [[nodiscard]] Nanoseconds to_world(Nanoseconds local) const { return local + offset_; }
  void resync();

 private:
  const WorldLink& link_;
  Clock& clock_;
  Nanoseconds offset_{0};
};

}  // namespace granular::rig
