// `dancerl dashboard` and `dancerl report` in a real browser: headless Chromium (Debian's
// chromium) loads the served page (waiting past one of its refreshes) and the report file;
// neither logs anything to the console (no script error, no blocked or failed load: the
// page's policy forbids anything from elsewhere), and each shows one curve per metric of a
// run made by the test through MetricsStore. The screenshots stay in the build tree
// (tests/dashboard/dashboard.png, report.png). Also over HTTP: 404 outside the pages, the
// database unchanged, and one line for a port in use or a file that is not dancerl's.
// Skipped, saying so, when chromium is not installed.
//
// Looked at by eye (dashboard.png and report.png, 1280x2400): the header with the database
// and "refreshed <time>" (the script ran), the runs table with tiny-run selected, nine
// training charts in rows of three (r_imit rising 0.5 -> 0.61, r_anti falling 0.3 -> 0.278,
// penetration falling 0.2 -> 0.145, the objective's saw-tooth 0 / 0.01 / 0.02, the gradient
// norm's 1/(1+v)), seven held-out charts with dots at versions 0, 5, 10, 11, the
// base-against-last table (penetration -27.5 % and FID_k -36.7 % green, PFC +1.4 % red),
// parameters and processes; the report the same without refresh, with the video link.

#include <gtest/gtest.h>
#include <httplib.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "core/common/binary_io.hpp"
#include "tests/dashboard/fill.hpp"
#include "tests/dashboard/harness.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl::dashboard {
namespace {

namespace fs = std::filesystem;
using dancerl::testing::dancerl_exe;
using dancerl::testing::run_shell;

constexpr int kCharts = 9 + 7;  // training and evaluation curves fill_run gives

using testing::browse;
using testing::curves;
using testing::have_chromium;
using testing::read_all;

class DashboardBrowser : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("dancerl_browser_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    out_ = fs::path(DANCERL_BINARY_DIR) / "tests" / "dashboard";
    fs::create_directories(out_);
    db_ = (dir_ / "metrics.db").string();
    ASSERT_TRUE(testing::fill_run(db_, "tiny-run", 12));
  }
  void TearDown() override {
    stop_dashboard();
    fs::remove_all(dir_);
  }

  // Starts `dancerl dashboard ARGS` and waits for its URL line; returns the port.
  int start_dashboard(const std::vector<std::string>& args) {
    std::vector<std::string> all{"dashboard"};
    all.insert(all.end(), args.begin(), args.end());
    pid_ = testing::spawn_dancerl(all, dir_ / "dashboard.out");
    const int port = testing::wait_for_port(dir_ / "dashboard.out", 10);
    if (port < 0) ADD_FAILURE() << "no URL: " << testing::read_all(dir_ / "dashboard.out");
    return port;
  }
  int stop_dashboard() {
    const int code = testing::stop(pid_);
    pid_ = -1;
    return code;
  }

  fs::path dir_, out_;
  std::string db_;
  pid_t pid_ = -1;
};

TEST_F(DashboardBrowser, ServedPageShowsACurvePerMetric) {
  if (!have_chromium()) GTEST_SKIP() << "chromium is not installed (deploy/install-deps.sh)";
  const auto before = read_file_bytes(db_);
  const int port = start_dashboard({"--db", db_, "--port", "0", "--refresh", "1"});
  ASSERT_GT(port, 0);
  const std::string url = "http://127.0.0.1:" + std::to_string(port) + "/?run=tiny-run";
  // 2.5 s of the page's time: its script has replaced the content twice by then.
  const testing::Browser b = browse(url, dir_, out_ / "dashboard.png", 2500);
  ASSERT_EQ(b.exit_code, 0);
  EXPECT_EQ(b.console, "") << "the page logged to the console";
  const auto shown = curves(b.dom);
  EXPECT_EQ(shown.size(), static_cast<size_t>(kCharts)) << b.dom.substr(0, 2000);
  for (const char* metric :
       {"iter.mean_r_imit", "eval.penetration_rate", "eval.pfc", "eval.magnitude",
        "eval.mean_r_imit", "eval.bas", "eval.fid_k", "eval.div_k"})
    EXPECT_NE(std::find(shown.begin(), shown.end(), metric), shown.end()) << metric;
  EXPECT_NE(b.dom.find("id=\"base-vs-last\""), std::string::npos);
  EXPECT_NE(b.dom.find("refreshed "), std::string::npos) << "the refresh never ran";
  EXPECT_GT(fs::file_size(out_ / "dashboard.png"), 20000u);
  std::printf("  screenshot: %s\n", (out_ / "dashboard.png").c_str());

  // Over plain HTTP: the pages, 404 for everything else, and the database untouched.
  httplib::Client http("127.0.0.1", port);
  const auto page = http.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->get_header_value("Content-Security-Policy").find("default-src 'none'"),
            std::string::npos);
  const auto content = http.Get("/content?run=tiny-run");
  ASSERT_TRUE(content);
  EXPECT_EQ(content->status, 200);
  for (const char* path : {"/nope", "/metrics.db", "/../metrics.db", "/content/x", "/index.html"}) {
    const auto r = http.Get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 404) << path;
  }
  const auto unknown_run = http.Get("/?run=nope");
  ASSERT_TRUE(unknown_run);
  EXPECT_EQ(unknown_run->status, 404);
  const auto post = http.Post("/", "x", "text/plain");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 404);

  // A second dashboard on the same port: one line, exit 1.
  const auto busy = run_shell(dancerl_exe() + " dashboard --db " + db_ + " --port " +
                              std::to_string(port) + " 2>&1");
  EXPECT_EQ(busy.exit_code, 1);
  EXPECT_EQ(busy.output, "dancerl: error: dashboard: 127.0.0.1:" + std::to_string(port) +
                             ": cannot listen: Address already in use\n");

  EXPECT_EQ(stop_dashboard(), 0);
  const auto after = read_file_bytes(db_);
  ASSERT_TRUE(before && after);
  EXPECT_TRUE(*before == *after) << "the dashboard changed the database";
}

TEST_F(DashboardBrowser, ReportIsOneFileWithTheSameCurves) {
  if (!have_chromium()) GTEST_SKIP() << "chromium is not installed (deploy/install-deps.sh)";
  const fs::path report = dir_ / "report.html";
  std::ofstream(dir_ / "side_by_side.mp4") << "a video";  // linked, beside the database
  const auto made = run_shell(dancerl_exe() + " report --db " + db_ + " --run tiny-run --out " +
                              report.string() + " 2>&1");
  ASSERT_EQ(made.exit_code, 0) << made.output;
  const std::string html = read_all(report);
  EXPECT_NE(html.find("<a href=\"side_by_side.mp4\">"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  const testing::Browser b = browse("file://" + report.string(), dir_, out_ / "report.png", 500);
  ASSERT_EQ(b.exit_code, 0);
  EXPECT_EQ(b.console, "");
  EXPECT_EQ(curves(b.dom).size(), static_cast<size_t>(kCharts));
  fs::copy_file(report, out_ / "report.html", fs::copy_options::overwrite_existing);
}

TEST_F(DashboardBrowser, ForeignDatabaseIsOneLine) {
  const std::string foreign = (dir_ / "other.db").string();
  ASSERT_EQ(run_shell("sqlite3 " + foreign + " 'CREATE TABLE notes (t TEXT);'").exit_code, 0);
  const auto r = run_shell(dancerl_exe() + " dashboard --db " + foreign + " --port 0 2>&1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_EQ(r.output.rfind("dancerl: error: dashboard: " + foreign + ": ", 0), 0u) << r.output;
  const auto missing = run_shell(dancerl_exe() + " report --db " + dir_.string() +
                                 "/none.db --run x --out " + dir_.string() + "/r.html 2>&1");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_EQ(std::count(missing.output.begin(), missing.output.end(), '\n'), 1) << missing.output;
  EXPECT_FALSE(fs::exists(dir_ / "r.html"));
}

}  // namespace
}  // namespace dancerl::dashboard
