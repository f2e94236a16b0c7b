// The metric plots: tick choice, image size, that the lines are drawn where the data say,
// and the PNG file.
#include "plot/plot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "tests/storage/metrics_store/fixtures.hpp"

namespace dancerl::metrics_store {
namespace {

using testing::TempDir;

TEST(NiceTicks, StepsAreOneTwoOrFiveTimesAPowerOfTen) {
  EXPECT_EQ(nice_ticks(0, 1, 5), (std::vector<double>{0, 0.2, 0.4, 0.6000000000000001, 0.8, 1}));
  EXPECT_EQ(nice_ticks(-3, 17, 4), (std::vector<double>{0, 5, 10, 15}));
  // Step 0.005 would leave one tick (0.015); 0.002 gives the three asked for.
  const auto small = nice_ticks(0.0123, 0.0187, 3);
  ASSERT_EQ(small.size(), 3u);
  EXPECT_NEAR(small[1] - small[0], 0.002, 1e-12);
  EXPECT_NEAR(small.front(), 0.014, 1e-12);
  EXPECT_EQ(nice_ticks(0, 3, 10, true), (std::vector<double>{0, 1, 2, 3}));  // integer steps
  EXPECT_TRUE(nice_ticks(1, 1, 5).empty());
  EXPECT_TRUE(nice_ticks(0, NAN, 5).empty());
}

// Pixels of a colour (BGR), within a tolerance for anti-aliasing.
int count_colour(const cv::Mat& image, cv::Vec3b colour, int tolerance = 10) {
  int n = 0;
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
      if (std::abs(p[0] - colour[0]) <= tolerance && std::abs(p[1] - colour[1]) <= tolerance &&
          std::abs(p[2] - colour[2]) <= tolerance)
        ++n;
    }
  return n;
}

TEST(DrawPlot, DrawsEachSeriesInItsColourAtTheRightSize) {
  PlotPanel rising{
      "sample.r_imit",
      {{"run-a", {{0, 0.1, 4}, {1, 0.2, 4}, {2, 0.4, 4}}}, {"run-b", {{0, 0.3, 4}, {2, 0.2, 4}}}}};
  PlotPanel flat{"eval.pfc", {{"run-a", {{0, 1.0, 1}, {3, 1.0, 1}}}}};
  const std::vector<PlotPanel> panels = {rising, flat};
  const auto image = draw_plot(panels, {.width = 640, .height = 480, .title = "dancerl"});
  ASSERT_TRUE(image) << image.error().message;
  EXPECT_EQ(image->cols, 640);
  EXPECT_EQ(image->rows, 480);
  EXPECT_EQ(image->type(), CV_8UC3);
  const cv::Vec3b blue(180, 119, 31), orange(14, 127, 255);  // series 0 and 1
  const int blue_top = count_colour((*image)(cv::Rect(0, 0, 640, 240)), blue);
  const int blue_bottom = count_colour((*image)(cv::Rect(0, 240, 640, 240)), blue);
  const int orange_top = count_colour((*image)(cv::Rect(0, 0, 640, 240)), orange);
  const int orange_bottom = count_colour((*image)(cv::Rect(0, 240, 640, 240)), orange);
  EXPECT_GT(blue_top, 200);
  EXPECT_GT(blue_bottom, 200);
  EXPECT_GT(orange_top, 150);
  EXPECT_LT(orange_bottom, 5);  // run-b has no eval.pfc
  // The flat line of the second panel sits in the middle of its frame: a row of blue.
  const cv::Mat bottom = (*image)(cv::Rect(0, 240, 640, 240));
  int best_row = -1, best = 0;
  for (int y = 0; y < bottom.rows; ++y) {
    const int n = count_colour(bottom.row(y), blue);
    if (n > best) best = n, best_row = y;
  }
  EXPECT_GT(best, 400);
  // Panels of (480 - 30 title) / 2 = 225 px; the second starts at 255, its frame at 255 + 24
  // and is 225 - 24 - 38 = 163 px high: the middle is at 360.5, row 120.5 of `bottom`.
  EXPECT_NEAR(best_row, 120.5, 1.0);
}

TEST(DrawPlot, EmptyPanelsAndNonFiniteValuesDoNotFail) {
  const std::vector<PlotPanel> panels = {
      {"nothing", {}}, {"holes", {{"r", {{0, NAN, 1}, {1, 2.0, 1}, {2, INFINITY, 1}}}}}};
  const auto image = draw_plot(panels, {.width = 400, .height = 300});
  ASSERT_TRUE(image) << image.error().message;
  EXPECT_EQ(image->size(), cv::Size(400, 300));
}

TEST(DrawPlot, RefusesAnImageTooSmallForItsPanels) {
  const std::vector<PlotPanel> panels(4, PlotPanel{"m", {}});
  const auto image = draw_plot(panels, {.width = 640, .height = 300});
  ASSERT_FALSE(image);
  EXPECT_NE(image.error().message.find("too small for 4 panel(s)"), std::string::npos)
      << image.error().message;
  EXPECT_FALSE(draw_plot({}, {}));
}

TEST(WritePng, WritesAFileOpenCvReadsBack) {
  TempDir dir;
  const std::vector<PlotPanel> panels = {{"m", {{"r", {{0, 1, 1}, {1, 2, 1}}}}}};
  const auto image = draw_plot(panels, {.width = 320, .height = 200});
  ASSERT_TRUE(image);
  const std::string path = dir.file("plot.png");
  ASSERT_TRUE(write_png(path, *image));
  const cv::Mat back = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(back.size(), cv::Size(320, 200));
  EXPECT_EQ(cv::norm(back, *image, cv::NORM_INF), 0);  // PNG is lossless
  const auto bad = write_png(dir.file("no/such/folder/plot.png"), *image);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("no/such/folder/plot.png"), std::string::npos);
}

}  // namespace
}  // namespace dancerl::metrics_store
