#pragma once
// Test helper: a transport decorator that loses, duplicates and reorders what it sends.
#include <optional>

#include "granular/egm/transport.hpp"

namespace granular::egm::test {

class FaultyTransport final : public EgmTransport {
 public:
  FaultyTransport(EgmTransport& inner, int drop_every, int duplicate_every, int swap_every)
      : inner_(inner), drop_(drop_every), dup_(duplicate_every), swap_(swap_every) {}
  bool send(std::string_view bytes, const Endpoint& to) override {
    ++n_;
    if (drop_ && n_ % drop_ == 0) return true;
    if (swap_ && n_ % swap_ == 0 && !held_) {  // hold this one, send it after the next
      held_ = Datagram{std::string(bytes), to};
      return true;
    }
    inner_.send(bytes, to);
    if (dup_ && n_ % dup_ == 0) inner_.send(bytes, to);
    if (held_) {
      inner_.send(held_->bytes, held_->from);
      held_.reset();
    }
    return true;
  }
  std::optional<Datagram> receive() override { return inner_.receive(); }
  [[nodiscard]] Endpoint local() const override { return inner_.local(); }

 private:
  EgmTransport& inner_;
  int drop_, dup_, swap_, n_ = 0;
  std::optional<Datagram> held_;  // `from` holds the destination here
};

/// Records every datagram sent through it.
class RecordingTransport final : public EgmTransport {
 public:
  explicit RecordingTransport(EgmTransport& inner) : inner_(inner) {}
  bool send(std::string_view bytes, const Endpoint& to) override {
    sent.emplace_back(bytes);
    return inner_.send(bytes, to);
  }
  std::optional<Datagram> receive() override { return inner_.receive(); }
  [[nodiscard]] Endpoint local() const override { return inner_.local(); }
  std::vector<std::string> sent;

 private:
  EgmTransport& inner_;
};

}  // namespace granular::egm::test
