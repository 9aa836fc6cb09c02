#pragma once
// A one-line progress bar on a terminal ("[#####.....] 12/30 request 4 ..."), redrawn in
// place with '\r'. Silent when the stream is not a terminal (enabled = false).
#include <cstdio>
#include <string>

namespace granular::eval {

class ProgressBar {
 public:
  ProgressBar(std::FILE* out, bool enabled) : out_(out), enabled_(enabled) {}
  /// Redraws the bar at done/total with `label`. Does nothing when disabled or total <= 0.
  void update(int done, int total, const std::string& label);
  /// Ends the line if a bar was drawn.
  void finish();
  /// The text of the bar (without '\r'), `width` cells wide: for tests.
  [[nodiscard]] static std::string render(int done, int total, const std::string& label,
                                          int width = 30);

 private:
  std::FILE* out_;
  bool enabled_;
  bool drawn_ = false;
};

}  // namespace granular::eval
