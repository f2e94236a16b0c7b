#include "dashboard/svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace dancerl::dashboard {

std::string escape_html(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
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
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string short_number(double value) {
  if (!std::isfinite(value)) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", value);
  return text;
}

namespace {

std::string fixed(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f", v);
  return text;
}

}  // namespace

std::string line_chart(const std::string& metric, const std::string& title,
                       const std::vector<std::pair<double, double>>& points,
                       const ChartStyle& style) {
  // Plot area inside margins for the labels: left 56 px, right 12, top 26, bottom 28.
  const double left = 56, right = style.width - 12.0, top = 26, bottom = style.height - 28.0;
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  int finite = 0;
  for (const auto& [x, y] : points) {
    if (!std::isfinite(x) || !std::isfinite(y)) continue;
    ++finite;
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  if (finite == 0) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  if (x1 - x0 < 1e-12) x0 -= 0.5, x1 += 0.5;  // one version: centred
  if (y1 - y0 < 1e-12 * std::max(1.0, std::abs(y0))) {
    const double pad = std::max(std::abs(y0) * 0.05, 1e-6);
    y0 -= pad, y1 += pad;
  }
  const auto px = [&](double x) { return left + (x - x0) / (x1 - x0) * (right - left); };
  const auto py = [&](double y) { return bottom - (y - y0) / (y1 - y0) * (bottom - top); };

  std::string svg = "<svg class=\"chart\" data-metric=\"" + escape_html(metric) +
                    "\" data-points=\"" + std::to_string(finite) + "\" width=\"" +
                    std::to_string(style.width) + "\" height=\"" + std::to_string(style.height) +
                    "\" viewBox=\"0 0 " + std::to_string(style.width) + " " +
                    std::to_string(style.height) +
                    "\" xmlns=\"http://www.w3.org/2000/svg\" "
                    "role=\"img\">";
  svg += "<title>" + escape_html(title) + "</title>";
  svg += "<rect x=\"0\" y=\"0\" width=\"100%\" height=\"100%\" fill=\"#fff\"/>";
  svg += "<text x=\"" + fixed(left) + "\" y=\"16\" class=\"t\">" + escape_html(title) + "</text>";
  // Axes and grid: the end values and the middle of y, the end versions of x.
  svg += "<path d=\"M" + fixed(left) + " " + fixed(top) + "V" + fixed(bottom) + "H" + fixed(right) +
         "\" stroke=\"#888\" fill=\"none\"/>";
  for (const double y : {y0, (y0 + y1) / 2, y1}) {
    svg += "<line x1=\"" + fixed(left) + "\" x2=\"" + fixed(right) + "\" y1=\"" + fixed(py(y)) +
           "\" y2=\"" + fixed(py(y)) + "\" stroke=\"#eee\"/>";
    svg += "<text x=\"" + fixed(left - 4) + "\" y=\"" + fixed(py(y) + 4) +
           "\" text-anchor=\"end\" class=\"l\">" + short_number(y) + "</text>";
  }
  for (const double x : {x0, x1})
    svg += "<text x=\"" + fixed(px(x)) + "\" y=\"" + fixed(bottom + 16) +
           "\" text-anchor=\"middle\" class=\"l\">" + short_number(x) + "</text>";
  svg += "<text x=\"" + fixed((left + right) / 2) + "\" y=\"" + fixed(bottom + 26) +
         "\" text-anchor=\"middle\" class=\"l\">version</text>";
  // The line, broken at missing values, and a dot per point with its value as a tooltip.
  std::string path, dots;
  bool pen_down = false;
  for (const auto& [x, y] : points) {
    if (!std::isfinite(x) || !std::isfinite(y)) {
      pen_down = false;
      continue;
    }
    path += (pen_down ? "L" : "M") + fixed(px(x)) + " " + fixed(py(y));
    pen_down = true;
    dots += "<circle cx=\"" + fixed(px(x)) + "\" cy=\"" + fixed(py(y)) + "\" r=\"2.5\" fill=\"" +
            style.colour + "\"><title>version " + short_number(x) + ": " + short_number(y) +
            "</title></circle>";
  }
  if (!path.empty())
    svg += "<path class=\"curve\" d=\"" + path + "\" stroke=\"" + style.colour +
           "\" stroke-width=\"1.8\" fill=\"none\"/>";
  svg += dots;
  if (finite == 0)
    svg += "<text x=\"" + fixed((left + right) / 2) + "\" y=\"" + fixed((top + bottom) / 2) +
           "\" text-anchor=\"middle\" class=\"l\">no values</text>";
  return svg + "</svg>";
}

}  // namespace dancerl::dashboard
