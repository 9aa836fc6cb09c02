#include "granular/eval/progress_bar.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace granular::eval {

std::string ProgressBar::render(int done, int total, const std::string& label, int width) {
  const int clamped = std::clamp(done, 0, std::max(total, 0));
  const int filled = total > 0 ? clamped * width / total : 0;
  return fmt::format("[{}{}] {}/{} {}", std::string(static_cast<std::size_t>(filled), '#'),
                     std::string(static_cast<std::size_t>(width - filled), '.'), clamped, total,
                     label);
}

void ProgressBar::update(int done, int total, const std::string& label) {
  if (!enabled_ || total <= 0) return;
  std::string line = render(done, total, label);
  if (line.size() > 100) line.resize(100);
  std::fprintf(out_, "\r%-100s", line.c_str());
  std::fflush(out_);
  drawn_ = true;
}

void ProgressBar::finish() {
  if (!drawn_) return;
  std::fputc('\n', out_);
  std::fflush(out_);
  drawn_ = false;
}

}  // namespace granular::eval
