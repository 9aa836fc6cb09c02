#pragma once
// Small inline-SVG charts for the bench report: a scatter with error bars and a y = x line
// (Fig. 10), grouped bars (Fig. 11) and lines (the learning curve). Pure functions of their
// data returning an <svg> element (no external assets, no script).
#include <string>
#include <vector>

namespace granular::eval::svg {

struct Series {
  std::string name;
  std::string colour;         ///< CSS colour
  std::vector<double> x, y;   ///< same length; NaN values are skipped
  std::vector<double> y_err;  ///< empty, or the half-height of an error bar per point
};

struct Axes {
  std::string id;  ///< the svg element's id
  std::string title;
  std::string x_label, y_label;
  int width_px = 560, height_px = 380;
};

/// Points with vertical error bars; `identity_line` draws y = x over the data range.
[[nodiscard]] std::string scatter(const Axes& axes, const std::vector<Series>& series,
                                  bool identity_line);
/// Polylines with markers.
[[nodiscard]] std::string lines(const Axes& axes, const std::vector<Series>& series);
/// Bars grouped by category (`categories[i]` under group i); series[k].y[i] is the bar of
/// series k in group i (NaN: no bar).
[[nodiscard]] std::string grouped_bars(const Axes& axes, const std::vector<std::string>& categories,
                                       const std::vector<Series>& series);

/// Escapes &, <, >, " for HTML/SVG text.
[[nodiscard]] std::string escape(const std::string& text);

}  // namespace granular::eval::svg
