#include "plot/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace dancerl::metrics_store {
namespace {

// Matplotlib's "tab10" palette, BGR.
const cv::Scalar kPalette[] = {{180, 119, 31},  {14, 127, 255}, {44, 160, 44},   {40, 39, 214},
                               {189, 103, 148}, {75, 86, 140},  {194, 119, 227}, {127, 127, 127},
                               {34, 189, 188},  {207, 190, 23}};
const cv::Scalar kBlack{0, 0, 0}, kWhite{255, 255, 255}, kGrid{225, 225, 225}, kText{40, 40, 40};
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kFontScale = 0.45;
constexpr int kMinPanelWidth = 200, kMinPanelHeight = 120;
// Margins of a panel, pixels: room for the y tick labels, the title and the x tick labels.
constexpr int kLeft = 78, kRight = 18, kTop = 24, kBottom = 38;
constexpr size_t kMaxMarkers = 60;  // more points than this: lines only

struct Range {
  double lo = INFINITY, hi = -INFINITY;
  void add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
};

cv::Size text_size(const std::string& text, double scale = kFontScale) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, 1, &baseline);
}

void put_text(cv::Mat& image, const std::string& text, cv::Point at, double scale = kFontScale,
              const cv::Scalar& colour = kText) {
  cv::putText(image, text, at, kFont, scale, colour, 1, cv::LINE_AA);
}

// A tick label with as many decimals as the step needs.
std::string tick_label(double value, double step) {
  char buf[64];
  if (std::abs(value) < step * 1e-6) value = 0;  // no "-0"
  const double magnitude = std::max(std::abs(value), step);
  if (magnitude >= 1e6 || step < 1e-4) {
    std::snprintf(buf, sizeof buf, "%.3g", value);
  } else {
    const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
    std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  }
  return buf;
}

// Pads a degenerate or tight range so that lines do not sit on the frame.
Range padded(Range r, bool integer) {
  if (r.lo == r.hi) {
    const double pad = integer ? 1.0 : (r.lo == 0 ? 1.0 : std::abs(r.lo) * 0.1);
    return {r.lo - pad, r.hi + pad};
  }
  // Versions: a little room so that the first and last markers are not cut by the frame.
  const double pad = (r.hi - r.lo) * (integer ? 0.02 : 0.06);
  return {r.lo - pad, r.hi + pad};
}

void draw_panel(cv::Mat& image, const cv::Rect& area, const PlotPanel& panel,
                const std::string& x_label, bool last) {
  const cv::Rect frame(area.x + kLeft, area.y + kTop, area.width - kLeft - kRight,
                       area.height - kTop - kBottom);
  put_text(image, panel.title, {frame.x, area.y + kTop - 8}, 0.5, kBlack);

  Range xs, ys;
  for (const PlotSeries& series : panel.series)
    for (const CurvePoint& p : series.points)
      if (std::isfinite(p.value)) {
        xs.add(static_cast<double>(p.version));
        ys.add(p.value);
      }
  cv::rectangle(image, frame, kBlack, 1);
  if (xs.empty()) {
    const std::string message = "no values";
    const cv::Size size = text_size(message);
    put_text(
        image, message,
        {frame.x + (frame.width - size.width) / 2, frame.y + (frame.height + size.height) / 2});
    return;
  }
  const Range x = padded(xs, true), y = padded(ys, false);
  const auto to_pixel = [&](double vx, double vy) {
    const double px = frame.x + (vx - x.lo) / (x.hi - x.lo) * frame.width;
    const double py = frame.y + frame.height - (vy - y.lo) / (y.hi - y.lo) * frame.height;
    return cv::Point2d(px, py);
  };

  // Grid and ticks.
  const int y_target = std::clamp(frame.height / 40, 2, 8);
  const auto y_ticks = nice_ticks(y.lo, y.hi, y_target);
  const double y_step = y_ticks.size() > 1 ? y_ticks[1] - y_ticks[0] : 1.0;
  for (double t : y_ticks) {
    const int py = static_cast<int>(std::lround(to_pixel(x.lo, t).y));
    cv::line(image, {frame.x + 1, py}, {frame.x + frame.width - 1, py}, kGrid, 1);
    cv::line(image, {frame.x - 4, py}, {frame.x, py}, kBlack, 1);
    const std::string label = tick_label(t, y_step);
    const cv::Size size = text_size(label);
    put_text(image, label, {frame.x - 7 - size.width, py + size.height / 2});
  }
  const int x_target = std::clamp(frame.width / 70, 2, 12);
  const auto x_ticks = nice_ticks(x.lo, x.hi, x_target, true);
  const double x_step = x_ticks.size() > 1 ? x_ticks[1] - x_ticks[0] : 1.0;
  for (double t : x_ticks) {
    const int px = static_cast<int>(std::lround(to_pixel(t, y.lo).x));
    cv::line(image, {px, frame.y + 1}, {px, frame.y + frame.height - 1}, kGrid, 1);
    cv::line(image, {px, frame.y + frame.height}, {px, frame.y + frame.height + 4}, kBlack, 1);
    const std::string label = tick_label(t, x_step);
    const cv::Size size = text_size(label);
    put_text(image, label, {px - size.width / 2, frame.y + frame.height + 8 + size.height});
  }
  cv::rectangle(image, frame, kBlack, 1);
  if (last && !x_label.empty()) {
    const cv::Size size = text_size(x_label);
    put_text(image, x_label, {frame.x + (frame.width - size.width) / 2, area.y + area.height - 5});
  }

  // The lines, clipped to the frame.
  cv::Mat inside = image(frame);
  const cv::Point2d origin(frame.x, frame.y);
  constexpr int kShift = 4;  // sub-pixel precision of the anti-aliased lines
  const auto fixed = [&](cv::Point2d p) {
    p -= origin;
    return cv::Point(static_cast<int>(std::lround(p.x * (1 << kShift))),
                     static_cast<int>(std::lround(p.y * (1 << kShift))));
  };
  for (size_t s = 0; s < panel.series.size(); ++s) {
    const auto& points = panel.series[s].points;
    const cv::Scalar colour = kPalette[s % std::size(kPalette)];
    bool have_previous = false;
    cv::Point previous;
    for (const CurvePoint& p : points) {
      if (!std::isfinite(p.value)) {
        have_previous = false;
        continue;
      }
      const cv::Point here = fixed(to_pixel(static_cast<double>(p.version), p.value));
      if (have_previous) cv::line(inside, previous, here, colour, 2, cv::LINE_AA, kShift);
      if (points.size() <= kMaxMarkers)
        cv::circle(inside, here, 3 << kShift, colour, cv::FILLED, cv::LINE_AA, kShift);
      previous = here;
      have_previous = true;
    }
  }

  // The legend: in one line right of the panel's title when it fits there (it then hides
  // no data), else in a box in the frame's top right corner.
  const int swatch = 22, gap = 14;
  int line_width = 0, legend_width = 0;
  for (const PlotSeries& series : panel.series) {
    const int w = text_size(series.label).width;
    line_width += swatch + w + gap;
    legend_width = std::max(legend_width, w);
  }
  const int title_end = frame.x + text_size(panel.title, 0.5).width + 2 * gap;
  const auto draw_entry = [&](size_t s, int x, int cy) {
    const cv::Scalar colour = kPalette[s % std::size(kPalette)];
    cv::line(image, {x, cy}, {x + swatch - 6, cy}, colour, 2, cv::LINE_AA);
    put_text(image, panel.series[s].label, {x + swatch - 1, cy + 5});
  };
  if (frame.x + frame.width - line_width >= title_end) {
    int x = frame.x + frame.width - line_width + gap;
    for (size_t s = 0; s < panel.series.size(); ++s) {
      draw_entry(s, x, area.y + kTop - 12);
      x += swatch + text_size(panel.series[s].label).width + gap;
    }
    return;
  }
  const int row = 16;
  const cv::Rect box(frame.x + frame.width - legend_width - swatch - 18, frame.y + 6,
                     legend_width + swatch + 12, row * static_cast<int>(panel.series.size()) + 6);
  if (box.x > frame.x && box.y + box.height < frame.y + frame.height) {
    cv::rectangle(image, box, kWhite, cv::FILLED);
    cv::rectangle(image, box, {160, 160, 160}, 1);
    for (size_t s = 0; s < panel.series.size(); ++s)
      draw_entry(s, box.x + 5, box.y + 3 + row * static_cast<int>(s) + row / 2);
  }
}

}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int target, bool integer) {
  std::vector<double> ticks;
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi) || target < 1) return ticks;
  // Of the steps m x 10^e (m = 1, 2, 5) near (hi - lo) / target, the one whose tick count
  // is nearest the target; on a tie the larger step.
  const double exponent = std::floor(std::log10((hi - lo) / target));
  double best_step = 0, best_miss = INFINITY;
  for (double e = exponent - 1; e <= exponent + 1; e += 1)
    for (double m : {1.0, 2.0, 5.0}) {
      const double step = integer ? std::max(1.0, m * std::pow(10.0, e)) : m * std::pow(10.0, e);
      const double count = std::floor(hi / step + 1e-9) - std::ceil(lo / step - 1e-9) + 1;
      const double miss = std::abs(count - target);
      if (miss < best_miss || (miss == best_miss && step > best_step)) {
        best_miss = miss;
        best_step = step;
      }
    }
  for (double k = std::ceil(lo / best_step - 1e-9); k * best_step <= hi + best_step * 1e-9; k += 1)
    ticks.push_back(k * best_step);
  return ticks;
}

Result<cv::Mat> draw_plot(std::span<const PlotPanel> panels, const PlotOptions& options) {
  if (panels.empty()) return fail("plot: no metric to draw");
  const int title_height = options.title.empty() ? 0 : 30;
  const int panels_n = static_cast<int>(panels.size());
  if (options.width < kMinPanelWidth || options.height - title_height < kMinPanelHeight * panels_n)
    return fail("plot: " + std::to_string(options.width) + "x" + std::to_string(options.height) +
                " pixels is too small for " + std::to_string(panels_n) + " panel(s) (each needs " +
                std::to_string(kMinPanelWidth) + "x" + std::to_string(kMinPanelHeight) + ")");
  try {
    cv::Mat image(options.height, options.width, CV_8UC3, kWhite);
    if (title_height > 0) {
      const cv::Size size = text_size(options.title, 0.6);
      put_text(image, options.title, {(options.width - size.width) / 2, 21}, 0.6, kBlack);
    }
    const int panel_height = (options.height - title_height) / panels_n;
    for (int i = 0; i < panels_n; ++i) {
      const cv::Rect area(0, title_height + i * panel_height, options.width, panel_height);
      draw_panel(image, area, panels[static_cast<size_t>(i)], options.x_label, i == panels_n - 1);
    }
    return image;
  } catch (const std::exception& e) {
    return fail(std::string("plot: drawing failed: ") + e.what());
  }
}

Status write_png(const std::string& path, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  try {
    if (!cv::imencode(".png", image, bytes)) return fail_file(path, "PNG encoding failed");
  } catch (const std::exception& e) {
    return fail_file(path, std::string("PNG encoding failed: ") + e.what());
  }
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return fail_file(path, "cannot open for writing");
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      out.close();
      std::remove(tmp.c_str());
      return fail_file(path, "write failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return fail_file(path, "cannot rename the temporary file into place");
  }
  return {};
}

}  // namespace dancerl::metrics_store
