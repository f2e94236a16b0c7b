// The whole RL loop as separate processes over real DDS: `dancerl launch local` starts an
// evaluator, a learner and 2 actors; a tiny model, 3 iterations. Versions 0 -> 3 must be
// published, the database must hold 3 iteration rows, and every accepted sample exactly
// once. The run uses the advantages beyond the paper (--contact-weight, --magnitude-weight):
// the actors' scores carry the self-contact force and the magnitude they need, so no sample
// is dropped for want of them.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "storage/metrics_store/store.hpp"
#include "tests/integration/tiny_run.hpp"

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using testing::read_text;
using testing::run_dancerl;

class RlLoop : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("dancerl_rl_loop_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const std::string error = testing::make_tiny_assets(dir_);
    ASSERT_TRUE(error.empty()) << error;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static fs::path dir_;
};
fs::path RlLoop::dir_;

TEST_F(RlLoop, ThreeIterationsWithTwoActorsOverDds) {
  const std::string db = (dir_ / "metrics.db").string();
  const std::string cmd = "launch local --actors 2 --iterations 3 --samples-per-iter 8 --samples-per-track 2 "
                          "--ddim-steps 8 --eval-every 3 --eval-windows 1 --learner-threads 1 --contact-weight 0.5 --magnitude-weight 0.25 --run itest --base " +
                          (dir_ / "tiny.ckpt").string() + " --corpus " + (dir_ / "corpus").string() +
                          " --db " + db + " --domain " + std::to_string(120 + getpid() % 80);
  // launch local writes runs/RUN/ under the working directory.
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_);
  const auto r = run_dancerl(cmd);
  fs::current_path(cwd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("iteration 3/3"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("version 0 vs version 3"), std::string::npos) << r.output;
  // The learner held version 0 until the evaluator had it (--wait-for-evaluator): its log
  // (launch local writes each role's output to runs/RUN/ROLE.log) does not say it gave up.
  const std::string learner_log = read_text(dir_ / "runs" / "itest" / "learner.log");
  EXPECT_NE(learner_log.find("dancerl learner: run itest"), std::string::npos) << learner_log;
  EXPECT_EQ(learner_log.find("no evaluator took version"), std::string::npos) << learner_log;

  auto store = metrics_store::MetricsStore::open(db, {.read_only = true});
  ASSERT_TRUE(store.has_value()) << store.error().message;
  const auto iterations = store->iterations("itest");
  ASSERT_TRUE(iterations.has_value());
  ASSERT_EQ(iterations->size(), 3u);
  for (int v = 0; v < 3; ++v) {
    const metrics_store::IterationRecord& it = (*iterations)[static_cast<size_t>(v)];
    EXPECT_EQ(it.version, v);
    EXPECT_EQ(it.samples, 8);
    bool contact_statistics = false, magnitude_statistics = false;
    for (const auto& [name, value] : it.metrics) {
      contact_statistics |= name == "fallback_contact";
      magnitude_statistics |= name == "fallback_magnitude";
    }
    EXPECT_TRUE(contact_statistics) << "version " << v;
    EXPECT_TRUE(magnitude_statistics) << "version " << v;
    for (const auto& [reason, n] : it.dropped) {
      EXPECT_NE(reason, "no_self_contact_metric");
      EXPECT_NE(reason, "no_magnitude_metric");
    }
  }
  const auto runs = store->runs();
  ASSERT_TRUE(runs.has_value());
  bool recorded = false, magnitude_recorded = false;
  for (const auto& summary : *runs)
    for (const auto& [name, value] : summary.run.params) {
      recorded |= summary.run.run_id == "itest" && name == "contact_weight" && value == "0.5";
      magnitude_recorded |= summary.run.run_id == "itest" && name == "magnitude_weight" && value == "0.25";
    }
  EXPECT_TRUE(recorded) << "the run's params lack contact_weight 0.5";
  EXPECT_TRUE(magnitude_recorded) << "the run's params lack magnitude_weight 0.25";
  const auto evaluations = store->evaluations("itest");
  ASSERT_TRUE(evaluations.has_value());
  ASSERT_EQ(evaluations->size(), 2u);  // v0 and the last version
  EXPECT_EQ(evaluations->back().version, 3);

  // Every sample row is one (version, task, actor); each task of versions 0..2 is there.
  const auto samples = store->samples("itest");
  ASSERT_TRUE(samples.has_value());
  std::set<std::tuple<int64_t, int64_t, std::string>> keys;
  std::map<int64_t, std::set<int64_t>> tasks;
  for (const metrics_store::SampleRecord& s : *samples) {
    EXPECT_TRUE(keys.emplace(s.version, s.task_id, s.actor_id).second) << "a duplicate row";
    EXPECT_TRUE(s.accepted) << s.refusal;
    tasks[s.version].insert(s.task_id);
  }
  for (int64_t v = 0; v < 3; ++v) EXPECT_EQ(tasks[v].size(), 8u) << "version " << v;
}

// A run stopped after 2 iterations goes on with `--resume` to 4 versions in all: the
// learner continues from its saved state (versions 2 and 3 are new rows), the evaluator
// evaluates the last version, and a run already there, or one never started, is refused.
TEST_F(RlLoop, ResumedRunGoesOnFromItsSavedVersion) {
  const std::string db = (dir_ / "resume.db").string();
  const std::string common = " --actors 2 --samples-per-iter 4 --samples-per-track 2 --ddim-steps 4 --eval-every 2 "
                             "--eval-windows 1 --learner-threads 1 --run rtest --corpus " + (dir_ / "corpus").string() +
                             " --db " + db + " --domain " + std::to_string(120 + (getpid() + 40) % 80);
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_);
  const auto first = run_dancerl("launch local --iterations 2 --base " + (dir_ / "tiny.ckpt").string() + common);
  const auto again = run_dancerl("launch local --resume --iterations 2" + common);
  const auto resumed = run_dancerl("launch local --resume --iterations 4" + common);
  const auto unknown = run_dancerl("launch local --resume --iterations 4 --run never-started");
  // --until-version counts the saved versions (what every start of a requeued Slurm job
  // passes): a learner resumed at version 4 with --until-version 4, or below, publishes
  // version 4 again and stops without an update (no actor is needed for that).
  const std::string learner = "learner --run rtest --resume --state runs/rtest/learner.state --corpus " +
                              (dir_ / "corpus").string() + " --domain " + std::to_string(120 + (getpid() + 40) % 80);
  const auto at_end = run_dancerl(learner + " --until-version 4");
  const auto below = run_dancerl(learner + " --until-version 3");
  fs::current_path(cwd);
  for (const auto* r : {&at_end, &below}) {
    EXPECT_EQ(r->exit_code, 0) << r->output;
    EXPECT_NE(r->output.find("run rtest: 0 iterations, last version 4"), std::string::npos) << r->output;
  }
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(again.exit_code, 0);
  EXPECT_NE(again.output.find("at version 2 already"), std::string::npos) << again.output;
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("from version 2"), std::string::npos) << resumed.output;
  EXPECT_NE(resumed.output.find("iteration 4/4"), std::string::npos) << resumed.output;
  EXPECT_EQ(resumed.output.find("iteration 1/4"), std::string::npos) << resumed.output;
  EXPECT_NE(unknown.exit_code, 0);
  EXPECT_NE(unknown.output.find("no saved learner state"), std::string::npos) << unknown.output;

  auto store = metrics_store::MetricsStore::open(db, {.read_only = true});
  ASSERT_TRUE(store.has_value()) << store.error().message;
  const auto iterations = store->iterations("rtest");
  ASSERT_TRUE(iterations.has_value());
  ASSERT_EQ(iterations->size(), 4u);
  for (int v = 0; v < 4; ++v) EXPECT_EQ((*iterations)[static_cast<size_t>(v)].version, v);
  const auto evaluations = store->evaluations("rtest");
  ASSERT_TRUE(evaluations.has_value());
  ASSERT_FALSE(evaluations->empty());
  EXPECT_EQ(evaluations->front().version, 0);
  EXPECT_EQ(evaluations->back().version, 4);
}

// A learner killed between two state saves leaves its last iteration record newer than its
// state (the record is written every iteration, the state every --checkpoint-every). Made
// here by putting back the state of version 2 beside the record of version 3: the resumed
// learner redoes version 2 and must not republish the stale record (launch would print
// "iteration 4/3" before "iteration 3/3").
TEST_F(RlLoop, ResumedRunDoesNotRepublishARecordNewerThanItsState) {
  const std::string db = (dir_ / "stale.db").string();
  const std::string common = " --actors 1 --samples-per-iter 2 --samples-per-track 2 --ddim-steps 4 --eval-every 10 "
                             "--eval-windows 1 --learner-threads 1 --run rstale --corpus " + (dir_ / "corpus").string() +
                             " --db " + db + " --domain " + std::to_string(120 + (getpid() + 60) % 80);
  const fs::path state = dir_ / "runs" / "rstale" / "learner.state";
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_);
  const auto first = run_dancerl("launch local --iterations 2 --base " + (dir_ / "tiny.ckpt").string() + common);
  std::error_code copied;
  fs::copy_file(state, dir_ / "state-v2", fs::copy_options::overwrite_existing, copied);
  const auto further = run_dancerl("launch local --resume --iterations 4" + common);
  fs::copy_file(dir_ / "state-v2", state, fs::copy_options::overwrite_existing, copied);
  const auto redone = run_dancerl("launch local --resume --iterations 3" + common);
  fs::current_path(cwd);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  ASSERT_FALSE(copied) << copied.message();
  ASSERT_EQ(further.exit_code, 0) << further.output;
  ASSERT_NE(further.output.find("iteration 4/4"), std::string::npos) << further.output;
  ASSERT_EQ(redone.exit_code, 0) << redone.output;
  EXPECT_NE(redone.output.find("from version 2"), std::string::npos) << redone.output;
  EXPECT_NE(redone.output.find("iteration 3/3"), std::string::npos) << redone.output;
  EXPECT_EQ(redone.output.find("iteration 4/"), std::string::npos) << redone.output;
  // --resume appends to the roles' logs: the learner's holds all three starts.
  const std::string learner_log = read_text(dir_ / "runs" / "rstale" / "learner.log");
  size_t starts = 0;
  for (size_t at = learner_log.find("dancerl learner: run rstale"); at != std::string::npos;
       at = learner_log.find("dancerl learner: run rstale", at + 1))
    ++starts;
  EXPECT_EQ(starts, 3u) << learner_log;
  // The redone version 2 holds one sample per task, the redone learner's.
  auto store = metrics_store::MetricsStore::open(db, {.read_only = true});
  ASSERT_TRUE(store.has_value()) << store.error().message;
  const auto samples = store->samples("rstale");
  ASSERT_TRUE(samples.has_value());
  std::map<int64_t, int> rows;
  for (const metrics_store::SampleRecord& s : *samples) ++rows[s.version];
  for (int64_t v = 0; v < 4; ++v) EXPECT_EQ(rows[v], 2) << "sample rows of version " << v;
}

}  // namespace
}  // namespace dancerl
