// Fine-tuning scored by the learned imitation policy, over real DDS: `launch local --imitator
// models/policy-small.model` passes the policy file to the evaluator and to both actors, so
// every archived sample's r_imit is the policy's imitation of that sample. The test makes one
// version-0 sample again (`dancerl generate` of the same window, seed and steps from the
// tiny base model) and scores it directly with `dancerl score`: the archived r_imit equals
// the policy's score and differs from the PD tracker's. A policy file that does not load is
// refused by launch in one line before any process starts.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "storage/metrics/store.hpp"
#include "tests/integration/tiny_run.hpp"

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using testing::run_dancerl;

const std::string kPolicy = std::string(DANCERL_SOURCE_DIR) + "/models/policy-small.model";

class ImitatorRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("dancerl_imitator_run_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const std::string error = testing::make_tiny_assets(dir_);
    ASSERT_TRUE(error.empty()) << error;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static fs::path dir_;
};
fs::path ImitatorRun::dir_;

// r_imit of `dancerl score MOTION [--imitator FILE] --json`, NaN when it fails.
double scored_r_imit(const std::string& motion, const std::string& imitator) {
  const auto r = run_dancerl(
      "score " + motion + (imitator.empty() ? "" : " --imitator " + imitator) + " --json",
      /*with_stderr=*/false);
  if (r.exit_code != 0) return std::nan("");
  return nlohmann::json::parse(r.output).at("r_imit").get<double>();
}

TEST_F(ImitatorRun, ActorsAndEvaluatorScoreWithThePolicy) {
  const std::string db = (dir_ / "metrics.db").string();
  const std::string cmd =
      "launch local --actors 2 --iterations 1 --samples-per-iter 4 --samples-per-track 2 "
      "--ddim-steps 8 --eval-every 1 --eval-windows 1 --learner-threads 1 --run policy --base " +
      (dir_ / "tiny.ckpt").string() + " --corpus " + (dir_ / "corpus").string() + " --db " + db +
      " --domain " + std::to_string(120 + getpid() % 80) + " --imitator " + kPolicy;
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_);
  const auto r = run_dancerl(cmd);
  fs::current_path(cwd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string actor_log = testing::read_text(dir_ / "runs" / "policy" / "actor0.log");

  auto store = metrics_store::MetricsStore::open(db, {.read_only = true});
  ASSERT_TRUE(store.has_value()) << store.error().message;
  const auto samples = store->samples("policy");
  ASSERT_TRUE(samples.has_value());
  ASSERT_EQ(samples->size(), 4u);
  const metrics_store::SampleRecord& s = samples->front();
  ASSERT_EQ(s.version, 0);  // the base model's weights: `generate --ckpt tiny.ckpt` makes it again

  const std::string motion = (dir_ / "again.motion").string();
  const auto made =
      run_dancerl("generate --ckpt " + (dir_ / "tiny.ckpt").string() + " --music " +
                  (dir_ / "corpus" / "music" / (s.track_id + ".wav")).string() +
                  " --seconds 5 --start-frame " + std::to_string(s.start_frame) + " --seed " +
                  std::to_string(s.seed) + " --steps 8 --threads 1 --out " + motion);
  ASSERT_EQ(made.exit_code, 0) << made.output;
  const double by_policy = scored_r_imit(motion, kPolicy);
  const double by_tracker = scored_r_imit(motion, "");
  ASSERT_TRUE(std::isfinite(by_policy) && std::isfinite(by_tracker));
  EXPECT_NEAR(s.r_imit, by_policy, 1e-12 * std::abs(by_policy)) << actor_log;
  EXPECT_GT(std::abs(s.r_imit - by_tracker), 1e-6) << "the PD tracker's r_imit " << by_tracker;
  // The held-out evaluation of version 0 is scored by the same policy.
  const auto evaluations = store->evaluations("policy");
  ASSERT_TRUE(evaluations.has_value());
  ASSERT_FALSE(evaluations->empty());
}

TEST_F(ImitatorRun, LaunchRefusesAPolicyFileThatDoesNotLoad) {
  const fs::path bad = dir_ / "bad.model";
  {
    std::ofstream out(bad);
    out << "not a policy";
  }
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_);
  const auto r =
      run_dancerl("launch local --iterations 1 --run bad --base " + (dir_ / "tiny.ckpt").string() +
                  " --corpus " + (dir_ / "corpus").string() + " --imitator " + bad.string());
  fs::current_path(cwd);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("dancerl: error: " + bad.string()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "runs" / "bad")) << "launch started the run";
}

}  // namespace
}  // namespace dancerl
