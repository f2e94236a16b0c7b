#pragma once
// Line plots of metric curves over weights versions, drawn with OpenCV alone (no GL, no
// gnuplot): one panel per metric stacked top to bottom, sharing nothing but the image; in
// each panel one line per series (a run), with axes, "nice" ticks (1, 2, 5 x 10^k), a grid
// and a legend. Used by `dancerl plot`.

#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "storage/metrics_store/store.hpp"

namespace dancerl::metrics_store {

struct PlotSeries {
  std::string label;               // shown in the legend (the run id)
  std::vector<CurvePoint> points;  // ascending version; non-finite values break the line
};

struct PlotPanel {
  std::string title;  // the metric's name
  std::vector<PlotSeries> series;
};

struct PlotOptions {
  int width = 960;  // pixels of the whole image
  int height = 540;
  std::string title;  // above the panels; none when empty
  std::string x_label = "weights version";
};

// The image (height x width, CV_8UC3, BGR). Fails on no panels or an image too small for
// them (each panel needs at least 200 x 120 pixels).
Result<cv::Mat> draw_plot(std::span<const PlotPanel> panels, const PlotOptions& options);

// The ticks inside [lo, hi]: the multiples of a step of 1, 2 or 5 x 10^k, the one whose
// tick count is nearest `target`. `integer`: the step is at least 1 (versions).
std::vector<double> nice_ticks(double lo, double hi, int target, bool integer = false);

// Writes `image` as a PNG: to a temporary file, then renamed into place.
Status write_png(const std::string& path, const cv::Mat& image);

}  // namespace dancerl::metrics_store
