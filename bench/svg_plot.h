#pragma once
// A small hand-written SVG writer for log-log line plots (used by bench/scaling_study.cc; no
// plotting library is available on the build machines). Header-only, no dependencies beyond
// the standard library. Points with non-positive or non-finite coordinates cannot be drawn on a
// log axis and are skipped; a series keeps its <polyline> (possibly with fewer points) so that
// every series is present in the file.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace clutterfly::bench {

struct SvgSeries {
  std::string label;   // legend text
  std::string key;     // written as data-series="key" on the polyline (for tests and tools)
  std::string color;   // any SVG colour
  std::string dash;    // stroke-dasharray, empty for a solid line
  std::vector<std::pair<double, double>> points;  // (x, y), drawn in this order
  std::vector<bool> hollow;  // optional, per point: draw an open marker (e.g. a time-limit run)
};

struct SvgPanel {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<SvgSeries> series;
};

inline std::string SvgEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

namespace svg_detail {

inline std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

inline bool Drawable(const std::pair<double, double>& p) {
  return std::isfinite(p.first) && std::isfinite(p.second) && p.first > 0 && p.second > 0;
}

// Decade range [10^lo, 10^hi] holding [min, max] (at least one decade).
inline std::pair<int, int> Decades(double min, double max) {
  if (!(min > 0) || !(max > 0) || !std::isfinite(min) || !std::isfinite(max)) return {0, 1};
  int lo = static_cast<int>(std::floor(std::log10(min) + 1e-9));
  int hi = static_cast<int>(std::ceil(std::log10(max) - 1e-9));
  if (hi <= lo) hi = lo + 1;
  return {lo, hi};
}

inline std::string DecadeLabel(int e) {
  if (e >= 0 && e <= 4) {
    long v = 1;
    for (int i = 0; i < e; ++i) v *= 10;
    return std::to_string(v);
  }
  if (e == -1) return "0.1";
  if (e == -2) return "0.01";
  if (e == -3) return "0.001";
  return "1e" + std::to_string(e);
}

}  // namespace svg_detail

// Panels in a grid of `columns` (row by row), each a log-log plot with its own legend; all
// panels share the same decade ranges so that they can be compared. Points below y_floor are
// left out (like non-positive ones). The footnote, if any, is written under the grid. Returns
// the document.
inline std::string RenderLogLogSvg(const std::string& title, const std::vector<SvgPanel>& panels,
                                   int columns = 2, double y_floor = 0.0,
                                   const std::string& footnote = "", int panel_width = 600,
                                   int panel_height = 360) {
  using namespace svg_detail;
  const int top = 40, margin_left = 70, margin_right = 160, margin_top = 30, margin_bottom = 50;
  const int plot_w = panel_width - margin_left - margin_right;
  const int plot_h = panel_height - margin_top - margin_bottom;
  const int n = static_cast<int>(std::max<size_t>(1, panels.size()));
  columns = std::max(1, std::min(columns, n));
  const int rows = (n + columns - 1) / columns;
  const int width = panel_width * columns;
  const int height = panel_height * rows + top + (footnote.empty() ? 0 : 20);
  auto drawable = [&](const std::pair<double, double>& pt) {
    return Drawable(pt) && pt.second >= y_floor;
  };
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
    << "\" viewBox=\"0 0 " << width << ' ' << height
    << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  o << "<rect x=\"0\" y=\"0\" width=\"" << width << "\" height=\"" << height
    << "\" fill=\"white\"/>\n";
  o << "<text x=\"" << width / 2 << "\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">"
    << SvgEscape(title) << "</text>\n";
  double xmin = std::numeric_limits<double>::infinity(), xmax = 0;
  double ymin = std::numeric_limits<double>::infinity(), ymax = 0;
  for (const SvgPanel& panel : panels) {
    for (const SvgSeries& s : panel.series) {
      for (const auto& pt : s.points) {
        if (!drawable(pt)) continue;
        xmin = std::min(xmin, pt.first);
        xmax = std::max(xmax, pt.first);
        ymin = std::min(ymin, pt.second);
        ymax = std::max(ymax, pt.second);
      }
    }
  }
  const auto [xlo, xhi] = Decades(xmin, xmax);
  const auto [ylo, yhi] = Decades(ymin, ymax);
  for (size_t p = 0; p < panels.size(); ++p) {
    const SvgPanel& panel = panels[p];
    const double x0 = static_cast<double>(static_cast<int>(p) % columns) * panel_width + margin_left;
    const double y0 = top + static_cast<double>(static_cast<int>(p) / columns) * panel_height +
                      margin_top;
    auto px = [&](double x) { return x0 + (std::log10(x) - xlo) / (xhi - xlo) * plot_w; };
    auto py = [&](double y) { return y0 + plot_h - (std::log10(y) - ylo) / (yhi - ylo) * plot_h; };
    o << "<g data-panel=\"" << p << "\">\n";
    o << "<text x=\"" << Num(x0 + plot_w / 2.0) << "\" y=\"" << Num(y0 - 10)
      << "\" text-anchor=\"middle\" font-size=\"13\">" << SvgEscape(panel.title) << "</text>\n";
    // Grid: decades solid, 2..9 faint.
    for (int e = xlo; e <= xhi; ++e) {
      for (int m = 1; m <= (e < xhi ? 9 : 1); ++m) {
        const double x = px(m * std::pow(10.0, e));
        o << "<line x1=\"" << Num(x) << "\" y1=\"" << Num(y0) << "\" x2=\"" << Num(x) << "\" y2=\""
          << Num(y0 + plot_h) << "\" stroke=\"" << (m == 1 ? "#bbbbbb" : "#eeeeee") << "\"/>\n";
      }
      o << "<text x=\"" << Num(px(std::pow(10.0, e))) << "\" y=\"" << Num(y0 + plot_h + 16)
        << "\" text-anchor=\"middle\">" << DecadeLabel(e) << "</text>\n";
    }
    for (int e = ylo; e <= yhi; ++e) {
      for (int m = 1; m <= (e < yhi ? 9 : 1); ++m) {
        const double y = py(m * std::pow(10.0, e));
        o << "<line x1=\"" << Num(x0) << "\" y1=\"" << Num(y) << "\" x2=\"" << Num(x0 + plot_w)
          << "\" y2=\"" << Num(y) << "\" stroke=\"" << (m == 1 ? "#bbbbbb" : "#eeeeee") << "\"/>\n";
      }
      o << "<text x=\"" << Num(x0 - 6) << "\" y=\"" << Num(py(std::pow(10.0, e)) + 4)
        << "\" text-anchor=\"end\">" << DecadeLabel(e) << "</text>\n";
    }
    o << "<rect x=\"" << Num(x0) << "\" y=\"" << Num(y0) << "\" width=\"" << plot_w
      << "\" height=\"" << plot_h << "\" fill=\"none\" stroke=\"black\"/>\n";
    o << "<text x=\"" << Num(x0 + plot_w / 2.0) << "\" y=\"" << Num(y0 + plot_h + 36)
      << "\" text-anchor=\"middle\">" << SvgEscape(panel.x_label) << "</text>\n";
    o << "<text transform=\"translate(" << Num(x0 - 50) << ',' << Num(y0 + plot_h / 2.0)
      << ") rotate(-90)\" text-anchor=\"middle\">" << SvgEscape(panel.y_label) << "</text>\n";
    for (size_t k = 0; k < panel.series.size(); ++k) {
      const SvgSeries& s = panel.series[k];
      o << "<polyline data-series=\"" << SvgEscape(s.key) << "\" fill=\"none\" stroke=\""
        << s.color << "\" stroke-width=\"1.8\"";
      if (!s.dash.empty()) o << " stroke-dasharray=\"" << s.dash << '"';
      o << " points=\"";
      bool first = true;
      for (const auto& pt : s.points) {
        if (!drawable(pt)) continue;
        o << (first ? "" : " ") << Num(px(pt.first)) << ',' << Num(py(pt.second));
        first = false;
      }
      o << "\"/>\n";
      for (size_t i = 0; i < s.points.size(); ++i) {
        if (!drawable(s.points[i])) continue;
        const bool hollow = i < s.hollow.size() && s.hollow[i];
        o << "<circle cx=\"" << Num(px(s.points[i].first)) << "\" cy=\""
          << Num(py(s.points[i].second)) << "\" r=\"3\" stroke=\"" << s.color << "\" fill=\""
          << (hollow ? "white" : s.color) << "\"/>\n";
      }
      const double ly = y0 + 8 + 18.0 * static_cast<double>(k);
      const double lx = x0 + plot_w + 12;
      o << "<line x1=\"" << Num(lx) << "\" y1=\"" << Num(ly) << "\" x2=\"" << Num(lx + 24)
        << "\" y2=\"" << Num(ly) << "\" stroke=\"" << s.color << "\" stroke-width=\"1.8\"";
      if (!s.dash.empty()) o << " stroke-dasharray=\"" << s.dash << '"';
      o << "/>\n<text x=\"" << Num(lx + 30) << "\" y=\"" << Num(ly + 4) << "\">"
        << SvgEscape(s.label) << "</text>\n";
    }
    o << "</g>\n";
  }
  if (!footnote.empty()) {
    o << "<text x=\"12\" y=\"" << height - 8 << "\" font-size=\"11\">" << SvgEscape(footnote)
      << "</text>\n";
  }
  o << "</svg>\n";
  return o.str();
}

}  // namespace clutterfly::bench
