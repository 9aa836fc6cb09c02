#include "granular/eval/svg.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace granular::eval::svg {

namespace {

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  void finalise(bool from_zero) {
    if (!std::isfinite(lo)) lo = 0, hi = 1;
    if (from_zero) lo = std::min(lo, 0.0);
    if (hi - lo < 1e-9) hi = lo + 1;
    const double pad = 0.05 * (hi - lo);
    if (!(from_zero && lo == 0.0)) lo -= pad;
    hi += pad;
  }
};

double nice_step(double span) {
  const double raw = span / 5.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * mag) return m * mag;
  return 10 * mag;
}

struct Frame {
  const Axes& a;
  Range x, y;
  double left = 64, right = 16, top = 32, bottom = 48;
  [[nodiscard]] double px(double v) const {
    return left + (v - x.lo) / (x.hi - x.lo) * (a.width_px - left - right);
  }
  [[nodiscard]] double py(double v) const {
    return a.height_px - bottom - (v - y.lo) / (y.hi - y.lo) * (a.height_px - top - bottom);
  }
};

std::string open(const Axes& a) {
  return fmt::format(
      "<svg id=\"{}\" class=\"figure\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" "
      "height=\"{}\" viewBox=\"0 0 {} {}\" font-family=\"sans-serif\" font-size=\"11\">\n"
      "<title>{}</title>\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      "<text x=\"{}\" y=\"18\" text-anchor=\"middle\" font-size=\"13\" "
      "font-weight=\"bold\">{}</text>\n",
      escape(a.id), a.width_px, a.height_px, a.width_px, a.height_px, escape(a.title),
      a.width_px / 2, escape(a.title));
}

std::string axes_box(const Frame& f, bool x_ticks) {
  const Axes& a = f.a;
  std::string s;
  const double x0 = f.left, x1 = a.width_px - f.right, y0 = f.top, y1 = a.height_px - f.bottom;
  s += fmt::format(
      "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" "
      "stroke=\"#333\"/>\n",
      x0, y0, x1 - x0, y1 - y0);
  const double ys = nice_step(f.y.hi - f.y.lo);
  for (double v = std::ceil(f.y.lo / ys) * ys; v <= f.y.hi + 1e-9; v += ys) {
    s += fmt::format(
        "<line x1=\"{:.1f}\" x2=\"{:.1f}\" y1=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#ddd\"/>"
        "<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>\n",
        x0, x1, f.py(v), f.py(v), x0 - 4, f.py(v) + 4, fmt::format("{:g}", v));
  }
  if (x_ticks) {
    const double xs = nice_step(f.x.hi - f.x.lo);
    for (double v = std::ceil(f.x.lo / xs) * xs; v <= f.x.hi + 1e-9; v += xs)
      s += fmt::format(
          "<line x1=\"{:.1f}\" x2=\"{:.1f}\" y1=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#ddd\"/>"
          "<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n",
          f.px(v), f.px(v), y0, y1, f.px(v), y1 + 14, fmt::format("{:g}", v));
  }
  s += fmt::format("<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", (x0 + x1) / 2,
                   a.height_px - 10, escape(a.x_label));
  s += fmt::format(
      "<text transform=\"translate(14 {:.1f}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
      (y0 + y1) / 2, escape(a.y_label));
  return s;
}

std::string legend(const Frame& f, const std::vector<Series>& series) {
  std::string s;
  double y = f.top + 14;
  for (const auto& se : series) {
    s += fmt::format(
        "<rect class=\"legend\" x=\"{:.1f}\" y=\"{:.1f}\" width=\"10\" height=\"10\" fill=\"{}\"/>"
        "<text x=\"{:.1f}\" y=\"{:.1f}\">{}</text>\n",
        f.left + 8, y - 9, se.colour, f.left + 22, y, escape(se.name));
    y += 14;
  }
  return s;
}

Frame frame_for(const Axes& a, const std::vector<Series>& series, bool from_zero, bool square) {
  Frame f{a, {}, {}};
  for (const auto& se : series) {
    for (std::size_t i = 0; i < se.x.size() && i < se.y.size(); ++i) {
      if (!std::isfinite(se.x[i]) || !std::isfinite(se.y[i])) continue;
      f.x.add(se.x[i]);
      const double e = i < se.y_err.size() && std::isfinite(se.y_err[i]) ? se.y_err[i] : 0.0;
      f.y.add(se.y[i] - e);
      f.y.add(se.y[i] + e);
    }
  }
  if (square) {
    const double lo = std::min(f.x.lo, f.y.lo), hi = std::max(f.x.hi, f.y.hi);
    f.x.lo = f.y.lo = lo;
    f.x.hi = f.y.hi = hi;
  }
  f.x.finalise(from_zero);
  f.y.finalise(from_zero);
  return f;
}

}  // namespace

std::string escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string scatter(const Axes& a, const std::vector<Series>& series, bool identity_line) {
  const Frame f = frame_for(a, series, false, identity_line);
  std::string s = open(a) + axes_box(f, true);
  if (identity_line)
    s += fmt::format(
        "<line class=\"identity\" x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" "
        "stroke=\"#888\" stroke-dasharray=\"4 3\"/>\n",
        f.px(f.x.lo), f.py(f.x.lo), f.px(f.x.hi), f.py(f.x.hi));
  for (const auto& se : series) {
    for (std::size_t i = 0; i < se.x.size() && i < se.y.size(); ++i) {
      if (!std::isfinite(se.x[i]) || !std::isfinite(se.y[i])) continue;
      if (i < se.y_err.size() && std::isfinite(se.y_err[i]))
        s += fmt::format(
            "<line class=\"errorbar\" x1=\"{0:.1f}\" x2=\"{0:.1f}\" y1=\"{1:.1f}\" y2=\"{2:.1f}\" "
            "stroke=\"{3}\" opacity=\"0.5\"/>",
            f.px(se.x[i]), f.py(se.y[i] - se.y_err[i]), f.py(se.y[i] + se.y_err[i]), se.colour);
      s +=
          fmt::format("<circle class=\"point\" cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3\" fill=\"{}\"/>\n",
                      f.px(se.x[i]), f.py(se.y[i]), se.colour);
    }
  }
  return s + legend(f, series) + "</svg>\n";
}

std::string lines(const Axes& a, const std::vector<Series>& series) {
  const Frame f = frame_for(a, series, true, false);
  std::string s = open(a) + axes_box(f, true);
  for (const auto& se : series) {
    std::string points;
    for (std::size_t i = 0; i < se.x.size() && i < se.y.size(); ++i) {
      if (!std::isfinite(se.x[i]) || !std::isfinite(se.y[i])) continue;
      points += fmt::format("{:.1f},{:.1f} ", f.px(se.x[i]), f.py(se.y[i]));
      s += fmt::format("<circle class=\"point\" cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3\" fill=\"{}\"/>",
                       f.px(se.x[i]), f.py(se.y[i]), se.colour);
    }
    s += fmt::format(
        "<polyline class=\"curve\" points=\"{}\" fill=\"none\" stroke=\"{}\" "
        "stroke-width=\"2\"/>\n",
        points, se.colour);
  }
  return s + legend(f, series) + "</svg>\n";
}

std::string grouped_bars(const Axes& a, const std::vector<std::string>& categories,
                         const std::vector<Series>& series) {
  Frame f{a, {}, {}};
  for (const auto& se : series)
    for (double v : se.y) f.y.add(v);
  f.y.finalise(true);
  f.x.lo = 0;
  f.x.hi = static_cast<double>(std::max<std::size_t>(categories.size(), 1));
  std::string s = open(a) + axes_box(f, false);
  const double group_w = f.px(1) - f.px(0);
  const double bar_w = 0.8 * group_w / static_cast<double>(std::max<std::size_t>(series.size(), 1));
  for (std::size_t g = 0; g < categories.size(); ++g) {
    const double gx = f.px(static_cast<double>(g)) + 0.1 * group_w;
    for (std::size_t k = 0; k < series.size(); ++k) {
      if (g >= series[k].y.size() || !std::isfinite(series[k].y[g])) continue;
      const double v = series[k].y[g];
      s += fmt::format(
          "<rect class=\"bar\" x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" "
          "fill=\"{}\">"
          "<title>{} {}: {:.1f}</title></rect>",
          gx + bar_w * static_cast<double>(k), f.py(v), bar_w, f.py(0) - f.py(v), series[k].colour,
          escape(series[k].name), escape(categories[g]), v);
    }
    s += fmt::format("<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n",
                     f.px(static_cast<double>(g) + 0.5), a.height_px - f.bottom + 14,
                     escape(categories[g]));
  }
  return s + legend(f, series) + "</svg>\n";
}

}  // namespace granular::eval::svg
