// `dancerl query` and `dancerl plot`, run as a user would, on a database made here.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "storage/metrics_store/store.hpp"
#include "tests/storage/metrics_store/fixtures.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl::metrics_store {
namespace {

using testing::make_sample;
using testing::TempDir;

using dancerl::testing::CommandResult;

CommandResult run(const std::string& args, bool with_stderr = true) {
  return dancerl::testing::run_dancerl(args, with_stderr);
}

// Run "a" (2 versions of samples, iterations, evaluations) and run "b" (one evaluation).
class MetricsCli : public ::testing::Test {
 protected:
  void SetUp() override {
    db_ = dir_.file("m.db");
    auto store = MetricsStore::open(db_);
    ASSERT_TRUE(store) << store.error().message;
    const std::vector<SampleRecord> batch = {
        make_sample("a", 0, 1, "h:1", 0.25), make_sample("a", 0, 2, "h:1", 0.75),
        make_sample("a", 1, 1, "h:1", 0.5), make_sample("a", 1, 2, "h:2", 1.0)};
    ASSERT_TRUE(store->append(batch));
    ASSERT_TRUE(store->put(RunRecord{"a", 1700000000.0, {{"lr", "1e-06"}, {"alpha", "1"}}}));
    ASSERT_TRUE(store->put(RunRecord{"b", 1700000100.0, {}}));
    ASSERT_TRUE(store->put(IterationRecord{"a", 0, 2, false, {{"loss", 0.5}}, {}, 1.0}));
    ASSERT_TRUE(store->put(IterationRecord{"a", 1, 2, false, {{"loss", 0.125}}, {}, 2.0}));
    ASSERT_TRUE(store->put(EvaluationRecord{"a", 0, 4, {{"penetration_rate", 0.05}}, 1.0}));
    ASSERT_TRUE(
        store->put(EvaluationRecord{"a", 1, 4, {{"penetration_rate", 0.03}, {"pfc", 1.5}}, 2.0}));
    ASSERT_TRUE(store->put(EvaluationRecord{"b", 0, 4, {{"penetration_rate", 0.07}}, 3.0}));
  }

  TempDir dir_;
  std::string db_;
};

TEST_F(MetricsCli, RunsAsATable) {
  const auto r = run("query --db " + db_ + " runs");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string want =
      "run_id  started (UTC)        iterations  last_version  samples  accepted  evaluations  "
      "actors  params\n"
      "------  -------------------  ----------  ------------  -------  --------  -----------  "
      "------  ----------------\n"
      "a       2023-11-14 22:13:20           2             1        4         4            2  "
      "     0  alpha=1 lr=1e-06\n"
      "b       2023-11-14 22:15:00           0             0        0         0            1  "
      "     0\n";
  EXPECT_EQ(r.output, want);
}

TEST_F(MetricsCli, CurveAsCsvAndJson) {
  auto r = run("query --db " + db_ + " curve r_imit --csv");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, "run_id,version,r_imit,count\na,0,0.5,2\na,1,0.75,2\n");
  r = run("query --db " + db_ + " --json curve iter.loss --run a");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[1]["run_id"], "a");
  EXPECT_EQ(j[1]["version"], 1);
  EXPECT_EQ(j[1]["value"], 0.125);
  EXPECT_EQ(j[1]["count"], 1);
}

TEST_F(MetricsCli, EvalTableCsvAndJson) {
  auto r = run("query --db " + db_ + " eval");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output,
            "run_id  version  samples  penetration_rate  pfc\n"
            "------  -------  -------  ----------------  ---\n"
            "a             0        4              0.05    -\n"
            "a             1        4              0.03  1.5\n"
            "b             0        4              0.07    -\n");
  r = run("query --db " + db_ + " eval --run b --csv");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, "run_id,version,samples,penetration_rate\nb,0,4,0.07\n");
  r = run("query --db " + db_ + " eval --run a --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[1]["metrics"]["pfc"], 1.5);
  EXPECT_EQ(j[0]["metrics"].size(), 1u);
}

TEST_F(MetricsCli, ErrorsNameWhatWasWrong) {
  auto r = run("query --db " + db_ + " curve r_imitt");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("no values of 'r_imitt' in any run (metrics with values: "),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("sample.r_imit"), std::string::npos) << r.output;
  r = run("query --db " + db_ + " eval --run zz");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("no run 'zz' (runs: a, b)"), std::string::npos) << r.output;
  r = run("query --db " + dir_.file("absent.db") + " runs");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("absent.db: cannot open"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir_.file("absent.db")));
  r = run("query --db " + db_ + " curve bogus.x");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("unknown source 'bogus'"), std::string::npos) << r.output;
}

TEST_F(MetricsCli, PlotWritesAPngOfTheAskedSize) {
  const std::string out = dir_.file("curves.png");
  auto r = run("plot --db " + db_ + " --metric r_imit --metric eval.penetration_rate --out " + out +
               " --width 800 --height 600 --title test");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("800x600, 2 metric(s), 2 run(s)"), std::string::npos) << r.output;
  const cv::Mat image = cv::imread(out, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, 800);
  EXPECT_EQ(image.rows, 600);
  r = run("plot --db " + db_ + " --metric iter.nothing --out " + dir_.file("no.png"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_FALSE(std::filesystem::exists(dir_.file("no.png")));
}

}  // namespace
}  // namespace dancerl::metrics_store
