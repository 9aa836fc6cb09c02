#pragma once
// A seeded EgmTransport decorator for the reliability tests: loses a fraction of the
// datagrams it sends and receives, and lets a test inject garbage datagrams as if they came
// from `from`.
#include <deque>
#include <random>

#include "granular/egm/transport.hpp"

namespace reliability {

class LossyEgmTransport final : public granular::egm::EgmTransport {
 public:
  LossyEgmTransport(granular::egm::EgmTransport& inner, double loss, std::uint64_t seed)
      : inner_(inner), loss_(loss), rng_(seed) {}
  bool send(std::string_view bytes, const granular::egm::Endpoint& to) override {
    if (lost()) return true;
    return inner_.send(bytes, to);
  }
  std::optional<granular::egm::Datagram> receive() override {
    if (!injected_.empty()) {
      auto d = injected_.front();
      injected_.pop_front();
      return d;
    }
    while (auto d = inner_.receive()) {
      if (!lost()) return d;
    }
    return std::nullopt;
  }
  [[nodiscard]] granular::egm::Endpoint local() const override { return inner_.local(); }
  /// Changes the fraction lost from now on (0..1).
  void set_loss(double loss) { loss_ = loss; }
  void inject(std::string bytes, granular::egm::Endpoint from) {
    injected_.push_back({std::move(bytes), std::move(from)});
  }
  std::uint64_t dropped = 0;

 private:
  bool lost() {
    if (loss_ <= 0 || std::uniform_real_distribution<double>(0, 1)(rng_) >= loss_) return false;
    ++dropped;
    return true;
  }
  granular::egm::EgmTransport& inner_;
  double loss_;
  std::mt19937_64 rng_;
  std::deque<granular::egm::Datagram> injected_;
};

}  // namespace reliability
