// The dashboard's data and page from a database filled through MetricsStore: which curves
// it finds, the base-vs-last table's numbers, one SVG per metric, escaping of names from the
// file, and that reading never changes the file.

#include "dashboard/page.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <regex>

#include "core/common/binary_io.hpp"
#include "dashboard/data.hpp"
#include "dashboard/svg.hpp"
#include "tests/dashboard/fill.hpp"

namespace dancerl::dashboard {
namespace {

namespace fs = std::filesystem;

class DashboardPage : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("dancerl_page_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    db_ = (dir_ / "metrics.db").string();
    ASSERT_TRUE(testing::fill_run(db_, "rl-<1>", 12));
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  std::string db_;
};

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST_F(DashboardPage, CurvesTableAndProcesses) {
  const auto data = read_dashboard(db_);
  ASSERT_TRUE(data) << data.error().message;
  ASSERT_TRUE(data->run);
  const RunDetail& run = *data->run;
  EXPECT_EQ(run.summary.run.run_id, "rl-<1>");
  std::vector<std::string> training, evaluation;
  for (const auto& c : run.training) training.push_back(c.metric);
  for (const auto& c : run.evaluation) evaluation.push_back(c.metric);
  EXPECT_EQ(training, (std::vector<std::string>{
                          "iter.mean_r_imit", "iter.mean_r_anti", "sample.penetration_rate",
                          "sample.pfc", "sample.magnitude", "sample.failed", "iter.objective",
                          "iter.grad_norm", "iter.dropped"}));
  EXPECT_EQ(evaluation,
            (std::vector<std::string>{"eval.penetration_rate", "eval.pfc", "eval.magnitude",
                                      "eval.mean_r_imit", "eval.bas", "eval.fid_k", "eval.div_k"}));
  ASSERT_EQ(run.training[0].points.size(), 12u);
  EXPECT_DOUBLE_EQ(run.training[0].points[11].second, 0.5 + 0.01 * 11);
  ASSERT_EQ(run.evaluation[0].points.size(), 4u);  // versions 0, 5, 10, 11
  EXPECT_DOUBLE_EQ(run.evaluation[0].points[3].first, 11);

  ASSERT_TRUE(run.base_vs_last);
  EXPECT_EQ(run.base_vs_last->first_version, 0);
  EXPECT_EQ(run.base_vs_last->last_version, 11);
  bool found = false;
  for (const auto& row : run.base_vs_last->rows)
    if (row.metric == "penetration_rate") {
      found = true;
      EXPECT_DOUBLE_EQ(row.first, 0.2);
      EXPECT_DOUBLE_EQ(row.last, 0.2 - 0.005 * 11);
    }
  EXPECT_TRUE(found);
  EXPECT_EQ(run.actors.size(), 3u);
}

TEST_F(DashboardPage, OneChartPerMetricAndEscapedNames) {
  const auto data = read_dashboard(db_);
  ASSERT_TRUE(data);
  const std::string report = render_page(*data, {});
  EXPECT_EQ(count(report, "<svg class=\"chart\""), 9 + 7);
  EXPECT_EQ(count(report, "<script"), 0);  // the report has no script
  EXPECT_EQ(count(report, "http://") - count(report, "http://www.w3.org/2000/svg"), 0);
  EXPECT_NE(report.find("Run rl-&lt;1&gt;"), std::string::npos);
  EXPECT_EQ(report.find("rl-<1>"), std::string::npos);
  // The penetration row: 0.2 -> 0.145 is -27.5 %, lower is better.
  EXPECT_NE(report.find("<td class=\"n better\">-27.5%</td>"), std::string::npos);

  const std::string served = render_page(*data, {.served = true, .refresh_s = 3});
  EXPECT_EQ(count(served, "<script>"), 1);
  EXPECT_NE(served.find("3000"), std::string::npos);
  EXPECT_NE(served.find("href=\"?run=rl-%3C1%3E\""), std::string::npos);
}

TEST(DashboardSvg, PointsMapToThePlotArea) {
  const std::string svg = line_chart("m", "a <b>", {{0, 1}, {10, 3}, {20, std::nan("")}});
  EXPECT_NE(svg.find("data-points=\"2\""), std::string::npos);
  EXPECT_NE(svg.find("a &lt;b&gt;"), std::string::npos);
  // x 0 -> left margin 56, x 10 (the largest) -> width - 12 = 368; y 1 -> bottom 192,
  // y 3 -> top 26.
  EXPECT_NE(svg.find("d=\"M56.0 192.0L368.0 26.0\""), std::string::npos) << svg;
}

TEST_F(DashboardPage, ReadingLeavesTheFileAsItWas) {
  const auto before = read_file_bytes(db_);
  ASSERT_TRUE(before);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(read_dashboard(db_, "rl-<1>"));
  const auto after = read_file_bytes(db_);
  ASSERT_TRUE(after);
  EXPECT_TRUE(*before == *after);
}

TEST_F(DashboardPage, UnknownRunAndForeignFile) {
  const auto none = read_dashboard(db_, "nope");
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().message, db_ + ": no run 'nope' (runs: rl-<1>)");
  const std::string text = (dir_ / "notes.db").string();
  {
    std::FILE* f = std::fopen(text.c_str(), "w");
    std::fputs("not a database\n", f);
    std::fclose(f);
  }
  const auto foreign = read_dashboard(text);
  ASSERT_FALSE(foreign);
  EXPECT_EQ(foreign.error().message.rfind(text + ": ", 0), 0u) << foreign.error().message;
}

}  // namespace
}  // namespace dancerl::dashboard
