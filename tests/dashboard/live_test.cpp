// The dashboard's live view of a running `dancerl launch local` (a tiny model, 2 actors,
// over DDS on a domain of this test's own): the page, refreshing, lists both actors, the
// learner and the evaluator as the monitor's listener sees them, next to the run's curves
// from the database the evaluator is writing. Headless Chromium checks what the page shows
// and that it logs nothing; the screenshot is build/tests/dashboard/live.png. Skipped when
// chromium is missing. Takes about a minute (corpus, 20 pre-training steps, the run).
//
// Looked at by eye (live.png, taken at version 0): "Live: DDS domain N, 4 participants,
// 0 stale", a row per process (two actors "waiting for new weights" with samples/s and
// published counts, the evaluator "evaluating", the learner "updating", "collected 8 of 8"),
// then the runs table and the first version's sample curves (one dot each) from the
// database the evaluator was writing, and the four processes it had archived.

#include <gtest/gtest.h>
#include <httplib.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "tests/dashboard/harness.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl::dashboard {
namespace {

namespace fs = std::filesystem;
using dancerl::testing::run_dancerl;

// The rows of the live table: the text between <table id="live"> and its </table>.
std::string live_table(const std::string& html) {
  const size_t at = html.find("<table id=\"live\">");
  if (at == std::string::npos) return {};
  return html.substr(at, html.find("</table>", at) - at);
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(DashboardLive, ShowsTheActorsOfARunningLaunch) {
  if (!testing::have_chromium())
    GTEST_SKIP() << "chromium is not installed (deploy/install-deps.sh)";
  const fs::path dir = fs::temp_directory_path() / ("dancerl_live_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path out = fs::path(DANCERL_BINARY_DIR) / "tests" / "dashboard";
  fs::create_directories(out);
  const auto corpus =
      run_dancerl("corpus make --out " + (dir / "corpus").string() + " --tracks 10 --dancers 2");
  ASSERT_EQ(corpus.exit_code, 0) << corpus.output;
  const auto base = run_dancerl("pretrain --corpus " + (dir / "corpus").string() + " --out " +
                                (dir / "tiny.ckpt").string() +
                                " --preset tiny --steps 20 --warmup 5 --validation-windows 0 "
                                "--threads 1");
  ASSERT_EQ(base.exit_code, 0) << base.output;

  const std::string domain = std::to_string(60 + getpid() % 40);
  const std::string db = (dir / "metrics.db").string();
  const pid_t launch = testing::spawn_dancerl({"launch",
                                               "local",
                                               "--actors",
                                               "2",
                                               "--iterations",
                                               "6",
                                               "--samples-per-iter",
                                               "8",
                                               "--samples-per-track",
                                               "2",
                                               "--ddim-steps",
                                               "8",
                                               "--eval-every",
                                               "3",
                                               "--eval-windows",
                                               "1",
                                               "--learner-threads",
                                               "1",
                                               "--run",
                                               "live",
                                               "--base",
                                               (dir / "tiny.ckpt").string(),
                                               "--corpus",
                                               (dir / "corpus").string(),
                                               "--db",
                                               db,
                                               "--domain",
                                               domain},
                                              dir / "launch.out", dir);
  // The evaluator creates the database as it starts; the dashboard needs it to exist.
  for (int i = 0; i < 600 && !fs::exists(db); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE(fs::exists(db)) << testing::read_all(dir / "launch.out");
  const pid_t dashboard = testing::spawn_dancerl(
      {"dashboard", "--db", db, "--domain", domain, "--port", "0", "--refresh", "1"},
      dir / "dashboard.out");
  const int port = testing::wait_for_port(dir / "dashboard.out", 20);
  ASSERT_GT(port, 0) << testing::read_all(dir / "dashboard.out");

  // Over HTTP until the listener has heard every role (heartbeats come every second; the
  // learner's first once it has loaded the model and the corpus).
  httplib::Client http("127.0.0.1", port);
  std::string table;
  const auto all_seen = [&] {
    return count(table, "<td>actor</td>") == 2 && count(table, "<td>learner</td>") == 1 &&
           count(table, "<td>evaluator</td>") == 1;
  };
  for (int i = 0; i < 240 && !all_seen(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    if (const auto r = http.Get("/content?run=live"); r && r->status == 200)
      table = live_table(r->body);
  }
  EXPECT_EQ(count(table, "<td>actor</td>"), 2) << table;
  EXPECT_EQ(count(table, "<td>learner</td>"), 1) << table;
  EXPECT_EQ(count(table, "<td>evaluator</td>"), 1) << table;

  // In the browser: the live table with the actors, nothing on the console.
  const testing::Browser b = testing::browse(
      "http://127.0.0.1:" + std::to_string(port) + "/?run=live", dir, out / "live.png", 1500);
  EXPECT_EQ(b.exit_code, 0);
  EXPECT_EQ(b.console, "");
  EXPECT_EQ(count(live_table(b.dom), "<td>actor</td>"), 2) << live_table(b.dom);

  EXPECT_EQ(testing::stop(dashboard), 0);
  testing::stop(launch);  // SIGTERM: launch stops its roles
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dancerl::dashboard
