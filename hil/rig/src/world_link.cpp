#include "granular/rig/world_link.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cstring>
#include <new>
#include <stdexcept>
#include <string>
#include <utility>

namespace granular::rig {

struct WorldLinkShared {
  std::atomic<std::uint32_t> magic;
  std::atomic<std::uint32_t> version;
  std::atomic<std::int64_t> world_time_ns;
  std::atomic<std::uint32_t> world_time_valid;
  // ADC ring: sample i lives at [i % kAdcRingSamples]; adc_count samples written so far.
  std::atomic<std::uint64_t> adc_count;
  std::atomic<std::int64_t> adc_t_ns[kAdcRingSamples];
  std::atomic<std::int32_t> adc_counts[kAdcRingSamples];
  // Scoop pose (seqlock).
  std::atomic<std::uint32_t> pose_seq;
  std::atomic<std::uint64_t> pose_bits[12];
  std::atomic<std::uint32_t> pose_published;
  // Vibration duty (double bits).
  std::atomic<std::uint64_t> duty_bits;
  // A test weight on the pan, mg (double bits).
  std::atomic<std::uint64_t> test_weight_bits;
  // Truth (double bits): source, scoop, target, lost.
  std::atomic<std::uint64_t> truth_bits[4];
  // Camera: requests counted by the camera, frames counted by the world; image (seqlock).
  std::atomic<std::uint64_t> frames_requested;
  std::atomic<std::uint64_t> frames_published;
  std::atomic<std::uint32_t> image_seq;
  std::atomic<std::int32_t> image_width_px;
  std::atomic<std::int32_t> image_height_px;
  std::atomic<std::int64_t> image_t_ns;
  unsigned char image[static_cast<std::size_t>(kMaxImageWidthPx) * kMaxImageHeightPx * 3];
};

static_assert(std::atomic<std::uint64_t>::is_always_lock_free);
static_assert(std::atomic<std::int64_t>::is_always_lock_free);
static_assert(std::atomic<std::uint32_t>::is_always_lock_free);

namespace {

std::pair<WorldLinkShared*, std::size_t> map_file(int fd) {
  const std::size_t size = sizeof(WorldLinkShared);
  void* p = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  if (p == MAP_FAILED)
    throw std::runtime_error(std::string("world link: mmap: ") + std::strerror(errno));
  return {static_cast<WorldLinkShared*>(p), size};
}

}  // namespace

WorldLink WorldLink::create(const std::filesystem::path& path) {
  const auto tmp = path.string() + ".new";
  const int fd = ::open(tmp.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0)
    throw std::runtime_error("world link: cannot create " + tmp + ": " + std::strerror(errno));
  if (ftruncate(fd, static_cast<off_t>(sizeof(WorldLinkShared))) != 0) {
    const int err = errno;
    ::close(fd);
    throw std::runtime_error("world link: cannot size " + tmp + ": " + std::strerror(err));
  }
  auto [shared, size] = map_file(fd);
  ::close(fd);
  // The file is zero-filled: construct the atomics in place (zero is every field's start).
  new (shared) WorldLinkShared{};
  shared->duty_bits.store(std::bit_cast<std::uint64_t>(0.0));
  shared->test_weight_bits.store(std::bit_cast<std::uint64_t>(0.0));
  for (auto& b : shared->truth_bits) b.store(std::bit_cast<std::uint64_t>(0.0));
  shared->version.store(kWorldLinkVersion);
  shared->magic.store(kWorldLinkMagic, std::memory_order_release);
  // Publish under the final name only when complete.
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    munmap(shared, size);
    throw std::runtime_error("world link: cannot rename " + tmp + ": " + std::strerror(errno));
  }
  return WorldLink(shared, size);
}

WorldLink WorldLink::open(const std::filesystem::path& path, Clock& clock, Nanoseconds timeout) {
  const auto deadline = clock.now() + timeout;
  int fd = -1;
  while ((fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC)) < 0) {
    if (clock.now() > deadline) {
      throw std::runtime_error("world link: " + path.string() +
                               " did not appear (is the world process running?)");
    }
    clock.sleep_for(std::chrono::milliseconds(10));
  }
  const off_t size = lseek(fd, 0, SEEK_END);
  if (size != static_cast<off_t>(sizeof(WorldLinkShared))) {
    ::close(fd);
    throw std::runtime_error("world link: " + path.string() +
                             " has the wrong size (another version?)");
  }
  auto [shared, mapped] = map_file(fd);
  ::close(fd);
  if (shared->magic.load(std::memory_order_acquire) != kWorldLinkMagic ||
      shared->version.load() != kWorldLinkVersion) {
    munmap(shared, mapped);
    throw std::runtime_error("world link: " + path.string() +
                             " is not a world link of this version");
  }
  return WorldLink(shared, mapped);
}

WorldLink::WorldLink(WorldLink&& other) noexcept
    : shared_(std::exchange(other.shared_, nullptr)), size_(std::exchange(other.size_, 0)) {}

WorldLink& WorldLink::operator=(WorldLink&& other) noexcept {
  if (this != &other) {
    if (shared_ != nullptr) munmap(shared_, size_);
    shared_ = std::exchange(other.shared_, nullptr);
    size_ = std::exchange(other.size_, 0);
  }
  return *this;
}

WorldLink::~WorldLink() {
  if (shared_ != nullptr) munmap(shared_, size_);
}

void WorldLink::publish_world_time(Nanoseconds world_now) {
  shared_->world_time_ns.store(world_now.count(), std::memory_order_release);
  shared_->world_time_valid.store(1, std::memory_order_release);
}

void WorldLink::publish_adc_sample(Nanoseconds t, std::int32_t counts) {
  const std::uint64_t i = shared_->adc_count.load(std::memory_order_relaxed);
  const std::size_t slot = i % kAdcRingSamples;
  shared_->adc_t_ns[slot].store(t.count(), std::memory_order_relaxed);
  shared_->adc_counts[slot].store(counts, std::memory_order_relaxed);
  shared_->adc_count.store(i + 1, std::memory_order_release);
}

std::optional<std::int32_t> WorldLink::adc_counts_at(Nanoseconds t) const {
  const std::uint64_t n = shared_->adc_count.load(std::memory_order_acquire);
  if (n == 0) return std::nullopt;
  // Search back from the newest; keep a margin of the ring that the writer may be reusing.
  const std::uint64_t usable = std::min<std::uint64_t>(n, kAdcRingSamples - 64);
  std::int32_t oldest = 0;
  for (std::uint64_t k = 0; k < usable; ++k) {
    const std::size_t slot = (n - 1 - k) % kAdcRingSamples;
    const std::int64_t ts = shared_->adc_t_ns[slot].load(std::memory_order_relaxed);
    const std::int32_t c = shared_->adc_counts[slot].load(std::memory_order_relaxed);
    if (ts <= t.count()) return c;
    oldest = c;
  }
  return oldest;
}

std::optional<Nanoseconds> WorldLink::world_time() const {
  if (shared_->world_time_valid.load(std::memory_order_acquire) == 0) return std::nullopt;
  return Nanoseconds{shared_->world_time_ns.load(std::memory_order_acquire)};
}

void WorldLink::publish_scoop_pose(const PoseInBase& pose) {
  const std::uint32_t s = shared_->pose_seq.load(std::memory_order_relaxed);
  shared_->pose_seq.store(s + 1, std::memory_order_relaxed);  // odd: writing
  std::atomic_thread_fence(std::memory_order_release);
  for (std::size_t i = 0; i < 9; ++i)
    shared_->pose_bits[i].store(std::bit_cast<std::uint64_t>(pose.rotation[i]),
                                std::memory_order_relaxed);
  for (std::size_t i = 0; i < 3; ++i)
    shared_->pose_bits[9 + i].store(std::bit_cast<std::uint64_t>(pose.translation_mm[i]),
                                    std::memory_order_relaxed);
  shared_->pose_seq.store(s + 2, std::memory_order_release);
  shared_->pose_published.store(1, std::memory_order_release);
}

PoseInBase WorldLink::scoop_pose() const {
  PoseInBase p;
  if (!scoop_pose_published()) return p;
  for (;;) {
    const std::uint32_t s1 = shared_->pose_seq.load(std::memory_order_acquire);
    if ((s1 & 1U) != 0) continue;
    for (std::size_t i = 0; i < 9; ++i)
      p.rotation[i] = std::bit_cast<double>(shared_->pose_bits[i].load(std::memory_order_relaxed));
    for (std::size_t i = 0; i < 3; ++i)
      p.translation_mm[i] =
          std::bit_cast<double>(shared_->pose_bits[9 + i].load(std::memory_order_relaxed));
    std::atomic_thread_fence(std::memory_order_acquire);
    if (shared_->pose_seq.load(std::memory_order_relaxed) == s1) return p;
  }
}

bool WorldLink::scoop_pose_published() const {
  return shared_->pose_published.load(std::memory_order_acquire) != 0;
}

void WorldLink::publish_vibration_duty(double duty_0_1) {
  shared_->duty_bits.store(std::bit_cast<std::uint64_t>(duty_0_1), std::memory_order_release);
}

void WorldLink::set_test_weight_mg(double mass_mg) {
  if (!(mass_mg >= -100000.0 && mass_mg <= 100000.0))
    throw std::invalid_argument("a test weight must be -100000..100000 mg, not " +
                                std::to_string(mass_mg) + " mg");
  shared_->test_weight_bits.store(std::bit_cast<std::uint64_t>(mass_mg), std::memory_order_release);
}

double WorldLink::test_weight_mg() const {
  return std::bit_cast<double>(shared_->test_weight_bits.load(std::memory_order_acquire));
}

double WorldLink::vibration_duty() const {
  return std::bit_cast<double>(shared_->duty_bits.load(std::memory_order_acquire));
}

void WorldLink::publish_truth(const Truth& t) {
  const double v[4] = {t.in_source_mg, t.in_scoop_mg, t.in_target_mg, t.lost_mg};
  for (std::size_t i = 0; i < 4; ++i)
    shared_->truth_bits[i].store(std::bit_cast<std::uint64_t>(v[i]), std::memory_order_release);
}

WorldLink::Truth WorldLink::truth() const {
  double v[4];
  for (std::size_t i = 0; i < 4; ++i)
    v[i] = std::bit_cast<double>(shared_->truth_bits[i].load(std::memory_order_acquire));
  return Truth{v[0], v[1], v[2], v[3]};
}

std::uint64_t WorldLink::request_frame() {
  return shared_->frames_requested.fetch_add(1, std::memory_order_acq_rel) + 1;
}

std::uint64_t WorldLink::frames_requested() const {
  return shared_->frames_requested.load(std::memory_order_acquire);
}

std::uint64_t WorldLink::frames_published() const {
  return shared_->frames_published.load(std::memory_order_acquire);
}

void WorldLink::publish_image(int width_px, int height_px, const std::uint8_t* bgr, Nanoseconds t) {
  if (width_px <= 0 || height_px <= 0 || width_px > kMaxImageWidthPx ||
      height_px > kMaxImageHeightPx) {
    throw std::invalid_argument("world link: image size out of range");
  }
  const std::uint32_t s = shared_->image_seq.load(std::memory_order_relaxed);
  shared_->image_seq.store(s + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  shared_->image_width_px.store(width_px, std::memory_order_relaxed);
  shared_->image_height_px.store(height_px, std::memory_order_relaxed);
  shared_->image_t_ns.store(t.count(), std::memory_order_relaxed);
  std::memcpy(shared_->image, bgr,
              static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px) * 3U);
  shared_->image_seq.store(s + 2, std::memory_order_release);
  shared_->frames_published.store(shared_->frames_requested.load(std::memory_order_acquire),
                                  std::memory_order_release);
}

bool WorldLink::read_image(std::uint64_t min_frame, std::vector<std::uint8_t>& bgr, int& width_px,
                           int& height_px) const {
  if (frames_published() < min_frame) return false;
  const std::uint32_t s1 = shared_->image_seq.load(std::memory_order_acquire);
  if ((s1 & 1U) != 0) return false;
  width_px = shared_->image_width_px.load(std::memory_order_relaxed);
  height_px = shared_->image_height_px.load(std::memory_order_relaxed);
  if (width_px <= 0 || height_px <= 0) return false;
  bgr.resize(static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px) * 3U);
  std::memcpy(bgr.data(), shared_->image, bgr.size());
  std::atomic_thread_fence(std::memory_order_acquire);
  return shared_->image_seq.load(std::memory_order_relaxed) == s1;
}

WorldTime::WorldTime(const WorldLink& link, Clock& clock, Nanoseconds timeout)
    : link_(link), clock_(clock) {
  const auto deadline = clock.now() + timeout;
  while (!link.world_time()) {
    if (clock.now() > deadline) throw std::runtime_error("world link: the world publishes no time");
    clock.sleep_for(std::chrono::milliseconds(5));
  }
  resync();
}

void WorldTime::resync() {
  if (const auto w = link_.world_time()) offset_ = *w - clock_.now();
}

}  // namespace granular::rig
