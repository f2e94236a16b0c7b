// MetricsStore's queries against values computed by hand from a small archive.
#include <gtest/gtest.h>

#include <cmath>

#include "storage/metrics_store/store.hpp"
#include "tests/storage/metrics_store/fixtures.hpp"

namespace dancerl::metrics_store {
namespace {

using testing::make_sample;
using testing::TempDir;

// Run "a": version 0 has samples r_imit 0.2, 0.4 and a refused 0.9; version 1 has 0.5,
// 0.7, 0.6 with one fall. make_sample gives penetration_rate = 0.01 x task id.
// Iterations 0 (loss 0.5, dropped 2 stale + 1 nan) and 1 (loss 0.25); evaluations at 0
// and 1. Run "b" started earlier; run "c" has a sample only (no run record yet).
class Queries : public ::testing::Test {
 protected:
  void SetUp() override {
    auto opened = MetricsStore::open(dir_.file("m.db"));
    ASSERT_TRUE(opened) << opened.error().message;
    store_.emplace(std::move(*opened));
    std::vector<SampleRecord> batch = {
        make_sample("a", 0, 1, "h:1", 0.2), make_sample("a", 0, 2, "h:1", 0.4),
        make_sample("a", 0, 3, "h:2", 0.9), make_sample("a", 1, 1, "h:1", 0.5),
        make_sample("a", 1, 2, "h:2", 0.7), make_sample("a", 1, 3, "h:2", 0.6),
        make_sample("c", 0, 1, "h:9", 0.1)};
    batch[2].accepted = false;
    batch[2].refusal = "wrong shape";
    batch[4].failed = true;
    ASSERT_TRUE(store_->append(batch));
    ASSERT_TRUE(store_->put(RunRecord{"a", 2000.0, {{"lr", "1e-06"}}}));
    ASSERT_TRUE(store_->put(RunRecord{"b", 1000.0, {}}));
    ASSERT_TRUE(store_->put(
        IterationRecord{"a", 0, 32, false, {{"loss", 0.5}}, {{"stale", 2}, {"nan", 1}}, 10.0}));
    ASSERT_TRUE(store_->put(IterationRecord{"a", 1, 30, false, {{"loss", 0.25}}, {}, 20.0}));
    ASSERT_TRUE(store_->put(EvaluationRecord{"a", 0, 8, {{"penetration_rate", 0.05}}, 11.0}));
    ASSERT_TRUE(store_->put(
        EvaluationRecord{"a", 1, 8, {{"penetration_rate", 0.03}, {"bas", 0.25}}, 21.0}));
    ASSERT_TRUE(store_->upsert(ActorRecord{"a", "h:1", "actor", "h", 1, 2, 3}));
  }

  // (version, value, count) triples of a curve.
  std::vector<std::tuple<int64_t, double, int64_t>> curve(const std::string& metric,
                                                          const std::string& run = "a") {
    const auto points = store_->curve(metric, run);
    EXPECT_TRUE(points) << points.error().message;
    std::vector<std::tuple<int64_t, double, int64_t>> out;
    if (points)
      for (const CurvePoint& p : *points) out.emplace_back(p.version, p.value, p.count);
    return out;
  }

  TempDir dir_;
  std::optional<MetricsStore> store_;
};

using Rows = std::vector<std::tuple<int64_t, double, int64_t>>;

void expect_near(const Rows& got, const Rows& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(std::get<0>(got[i]), std::get<0>(want[i])) << "row " << i;
    EXPECT_NEAR(std::get<1>(got[i]), std::get<1>(want[i]), 1e-12) << "row " << i;
    EXPECT_EQ(std::get<2>(got[i]), std::get<2>(want[i])) << "row " << i;
  }
}

TEST_F(Queries, SampleMeansLeaveRefusedSamplesOut) {
  expect_near(curve("r_imit"), {{0, 0.3, 2}, {1, 0.6, 3}});
  expect_near(curve("sample.r_imit"), {{0, 0.3, 2}, {1, 0.6, 3}});
  expect_near(curve("sample.failed"), {{0, 0.0, 2}, {1, 1.0 / 3, 3}});
  expect_near(curve("sample.penetration_rate"), {{0, 0.015, 2}, {1, 0.02, 3}});
  expect_near(curve("sample.count"), {{0, 2, 2}, {1, 3, 3}});
  expect_near(curve("sample.refused"), {{0, 1, 3}, {1, 0, 3}});
  expect_near(curve("r_policy"), {{0, 0.25, 2}, {1, 0.55, 3}});
}

TEST_F(Queries, IterationAndEvaluationCurves) {
  expect_near(curve("iter.loss"), {{0, 0.5, 1}, {1, 0.25, 1}});
  expect_near(curve("iter.samples"), {{0, 32, 1}, {1, 30, 1}});
  expect_near(curve("iter.dropped"), {{0, 3, 1}, {1, 0, 1}});
  expect_near(curve("iter.dropped.stale"), {{0, 2, 1}, {1, 0, 1}});
  expect_near(curve("eval.penetration_rate"), {{0, 0.05, 1}, {1, 0.03, 1}});
  expect_near(curve("eval.bas"), {{1, 0.25, 1}});
  expect_near(curve("eval.samples"), {{0, 8, 1}, {1, 8, 1}});
}

TEST_F(Queries, UnknownNamesAreErrorsAndMissingOnesEmpty) {
  EXPECT_TRUE(curve("iter.nothing").empty());
  EXPECT_TRUE(curve("r_imit", "b").empty());
  EXPECT_TRUE(curve("r_imit", "no such run").empty());
  const auto bad = store_->curve("foo.loss", "a");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("unknown source 'foo'"), std::string::npos)
      << bad.error().message;
  EXPECT_FALSE(store_->curve("iter.", "a"));
  // A name is bound, never pasted into the SQL.
  EXPECT_TRUE(curve("sample.x'; DROP TABLE samples; --").empty());
  EXPECT_EQ(store_->counts()->samples, 7);
}

TEST_F(Queries, CurveNamesListWhatHasRows) {
  const auto names = store_->curve_names("a");
  ASSERT_TRUE(names) << names.error().message;
  const std::vector<std::string> want = {
      "eval.bas",         "eval.penetration_rate", "eval.samples",        "iter.dropped",
      "iter.dropped.nan", "iter.dropped.stale",    "iter.loss",           "iter.samples",
      "iter.skipped",     "sample.count",          "sample.failed",       "sample.penetration_rate",
      "sample.pfc",       "sample.r_anti",         "sample.r_imit",       "sample.r_policy",
      "sample.refused",   "sample.sample_seconds", "sample.score_seconds"};
  EXPECT_EQ(*names, want);
  EXPECT_TRUE(store_->curve_names("b")->empty());
}

TEST_F(Queries, EvaluationsOfARun) {
  const auto evaluations = store_->evaluations("a");
  ASSERT_TRUE(evaluations);
  ASSERT_EQ(evaluations->size(), 2u);
  EXPECT_EQ((*evaluations)[1].version, 1);
  EXPECT_EQ((*evaluations)[1].metrics, (NamedValues{{"bas", 0.25}, {"penetration_rate", 0.03}}));
  EXPECT_TRUE(store_->evaluations("b")->empty());
}

TEST_F(Queries, RunsAreListedOldestFirstWithTheirProgress) {
  const auto runs = store_->runs();
  ASSERT_TRUE(runs) << runs.error().message;
  ASSERT_EQ(runs->size(), 3u);
  EXPECT_EQ((*runs)[0].run.run_id, "b");
  EXPECT_EQ((*runs)[0].last_version, -1);
  EXPECT_EQ((*runs)[0].samples, 0);
  const RunSummary& a = (*runs)[1];
  EXPECT_EQ(a.run.run_id, "a");
  EXPECT_EQ(a.run.started_unix_s, 2000.0);
  EXPECT_EQ(a.iterations, 2);
  EXPECT_EQ(a.last_version, 1);
  EXPECT_EQ(a.samples, 6);
  EXPECT_EQ(a.accepted_samples, 5);
  EXPECT_EQ(a.evaluations, 2);
  EXPECT_EQ(a.actors, 1);
  EXPECT_EQ(a.run.params.size(), 1u);
  EXPECT_EQ((*runs)[2].run.run_id, "c");  // no run record: no start time, listed last
  EXPECT_TRUE(std::isnan((*runs)[2].run.started_unix_s));
  EXPECT_EQ((*runs)[2].last_version, 0);
}

TEST_F(Queries, CountsOfOneRunAndOfTheFile) {
  const auto all = store_->counts();
  ASSERT_TRUE(all);
  EXPECT_EQ(all->runs, 3);
  EXPECT_EQ(all->samples, 7);
  EXPECT_EQ(all->accepted_samples, 6);
  EXPECT_EQ(all->sample_metrics, 14);
  EXPECT_EQ(all->iterations, 2);
  EXPECT_EQ(all->evaluations, 2);
  EXPECT_EQ(all->actors, 1);
  const auto a = store_->counts("a");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->runs, 1);
  EXPECT_EQ(a->samples, 6);
  EXPECT_EQ(a->sample_metrics, 12);
  EXPECT_EQ(store_->counts("zzz")->runs, 0);
}

}  // namespace
}  // namespace dancerl::metrics_store
