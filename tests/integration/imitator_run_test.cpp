// Fine-tuning scored by the learned imitation policy, over real DDS: `launch local --imitator
// models/policy-small.model` passes the policy file to the evaluator and to both actors, so
// every archived sample's r_imit is the policy's imitation of that sample. The test makes one
// version-0 sample again (`dancerl generate` of the same window, seed and steps from the
// tiny base model) and scores it directly with `dancerl score`: the archived r_imit equals
// the policy's score and differs from the PD tracker's. A policy file that does not load is
// refused by launch in one line before any process starts. The run also weights the FGD
// advantage (--fgd-weight): every sample carries the fgd metric it is made of.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "storage/metrics_store/store.hpp"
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

 public:
  static const fs::path& dir() { return dir_; }

 protected:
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

// The version-0 sample `s` made again from the tiny base model with `dancerl generate`
// (`options`: its guidance), as DIR/again.motion; "" when generate fails.
std::string remade(const metrics_store::SampleRecord& s, const std::string& options) {
  const fs::path dir = ImitatorRun::dir();
  const std::string motion = (dir / "again.motion").string();
  const auto made =
      run_dancerl("generate --ckpt " + (dir / "tiny.ckpt").string() + " --music " +
                  (dir / "corpus" / "music" / (s.track_id + ".wav")).string() +
                  " --seconds 5 --start-frame " + std::to_string(s.start_frame) + " --seed " +
                  std::to_string(s.seed) + " --steps 8 --threads 1 --out " + motion + options);
  EXPECT_EQ(made.exit_code, 0) << made.output;
  return made.exit_code == 0 ? motion : "";
}

// `launch local` of the tiny model, 1 iteration of 4 samples, with `options`; its exit code
// and output.
testing::CommandResult tiny_launch(const std::string& run, const std::string& options) {
  const fs::path dir = ImitatorRun::dir();
  const std::string cmd =
      "launch local --actors 2 --iterations 1 --samples-per-iter 4 --samples-per-track 2 "
      "--ddim-steps 8 --eval-every 1 --eval-windows 1 --learner-threads 1 --run " +
      run + " --base " + (dir / "tiny.ckpt").string() + " --corpus " + (dir / "corpus").string() +
      " --db " + (dir / (run + ".db")).string() + " --domain " +
      std::to_string(120 + getpid() % 80) + options;
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);
  const auto r = run_dancerl(cmd);
  fs::current_path(cwd);
  return r;
}

TEST_F(ImitatorRun, ActorsAndEvaluatorScoreWithThePolicy) {
  const std::string db = (dir_ / "policy.db").string();
  const auto r = tiny_launch("policy", " --imitator " + kPolicy + " --fgd-weight 0.5");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string actor_log = testing::read_text(dir_ / "runs" / "policy" / "actor0.log");

  auto store = metrics_store::MetricsStore::open(db, {.read_only = true});
  ASSERT_TRUE(store.has_value()) << store.error().message;
  const auto samples = store->samples("policy");
  ASSERT_TRUE(samples.has_value());
  ASSERT_EQ(samples->size(), 4u);
  const metrics_store::SampleRecord& s = samples->front();
  ASSERT_EQ(s.version, 0);  // the base model's weights: `generate --ckpt tiny.ckpt` makes it again

  const std::string motion = remade(s, "");
  ASSERT_FALSE(motion.empty());
  const double by_policy = scored_r_imit(motion, kPolicy);
  const double by_tracker = scored_r_imit(motion, "");
  ASSERT_TRUE(std::isfinite(by_policy) && std::isfinite(by_tracker));
  EXPECT_NEAR(s.r_imit, by_policy, 1e-12 * std::abs(by_policy)) << actor_log;
  EXPECT_GT(std::abs(s.r_imit - by_tracker), 1e-6) << "the PD tracker's r_imit " << by_tracker;
  // The held-out evaluation of version 0 carries the FGD metric.
  const auto evaluations = store->evaluations("policy");
  ASSERT_TRUE(evaluations.has_value());
  ASSERT_FALSE(evaluations->empty());
  bool fgd = false;
  for (const auto& [name, value] : evaluations->front().metrics) fgd |= name == "fgd" && value > 0;
  EXPECT_TRUE(fgd) << "no fgd in the evaluation";
  // --fgd-weight reached the learner: its FGD advantage was normalized (fallback_fgd counts
  // the batch-normalized samples) and no sample lacked the metric.
  const auto iterations = store->iterations("policy");
  ASSERT_TRUE(iterations.has_value());
  ASSERT_EQ(iterations->size(), 1u);
  bool fallback = false;
  for (const auto& [name, value] : iterations->front().metrics)
    fallback |= name == "fallback_fgd" && value == 4;
  EXPECT_TRUE(fallback) << "no fallback_fgd of 4 samples in the iteration record";
  for (const auto& [reason, n] : iterations->front().dropped) EXPECT_NE(reason, "no_fgd_metric");
}

// Foot-ground guidance and the contact hold on the actors: the archived sample is what
// `generate --fgd-guidance 1 --hold-contacts` makes of the same window and seed (scored alike,
// r_imit, PFC and FGD to the last digits), not what it makes unguided; and the learner's check
// of the actors' score gradients replayed a guided chain with its stored mean shifts (its
// recomputed log-probabilities and gradient agree with the actor's as closely as an unguided
// run's do).
TEST_F(ImitatorRun, GuidedActorsSampleWhatGenerateSamples) {
  const auto r = tiny_launch("guided", " --fgd-guidance 1 --hold-contacts");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto store =
      metrics_store::MetricsStore::open((dir_ / "guided.db").string(), {.read_only = true});
  ASSERT_TRUE(store.has_value()) << store.error().message;
  const auto samples = store->samples("guided");
  ASSERT_TRUE(samples.has_value());
  ASSERT_EQ(samples->size(), 4u);
  const metrics_store::SampleRecord& s = samples->front();
  ASSERT_EQ(s.version, 0);
  auto metric = [](const metrics_store::NamedValues& values, const std::string& name) {
    for (const auto& [n, v] : values)
      if (n == name) return v;
    return std::nan("");
  };
  auto direct = [](const std::string& motion) {
    const auto scored = run_dancerl("score " + motion + " --json", /*with_stderr=*/false);
    EXPECT_EQ(scored.exit_code, 0);
    return nlohmann::json::parse(scored.exit_code == 0 ? scored.output : "{}");
  };
  const std::string guided = remade(s, " --fgd-guidance 1 --hold-contacts");
  ASSERT_FALSE(guided.empty());
  const auto j = direct(guided);
  EXPECT_NEAR(s.r_imit, j.at("r_imit").get<double>(), 1e-12);
  EXPECT_NEAR(metric(s.metrics, "fgd"), j.at("metrics").at("fgd").get<double>(), 1e-9);
  EXPECT_NEAR(metric(s.metrics, "pfc"), j.at("metrics").at("pfc").get<double>(), 1e-9);
  const std::string plain = remade(s, "");
  ASSERT_FALSE(plain.empty());
  EXPECT_NE(metric(s.metrics, "pfc"), direct(plain).at("metrics").at("pfc").get<double>());
  const auto iterations = store->iterations("guided");
  ASSERT_TRUE(iterations.has_value());
  ASSERT_EQ(iterations->size(), 1u);
  // Version 0 is one the learner checks: one chain replayed beside the actors' gradients.
  EXPECT_EQ(metric(iterations->front().metrics, "verified_chains"), 1.0);
  EXPECT_LT(metric(iterations->front().metrics, "score_gradient_diff"), 1e-2);
  EXPECT_LT(metric(iterations->front().metrics, "max_log_prob_diff"), 1e-3);
}

TEST_F(ImitatorRun, LaunchRefusesAPolicyFileThatDoesNotLoadAndABadGuidanceWeight) {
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
  // A guidance weight out of range: one line naming it, before anything runs.
  for (const std::string& cmd :
       {"launch local --iterations 1 --run bad --base " + (dir_ / "tiny.ckpt").string() +
            " --corpus " + (dir_ / "corpus").string() + " --fgd-guidance -1",
        "generate --ckpt " + (dir_ / "tiny.ckpt").string() + " --music " +
            (dir_ / "corpus" / "music" / "t00.wav").string() + " --seconds 5 --out " +
            (dir_ / "never.motion").string() + " --fgd-guidance 20",
        std::string("actor --fgd-guidance 50 --exit-idle 1")}) {
    const auto refused = run_dancerl(cmd);
    EXPECT_NE(refused.exit_code, 0) << cmd;
    EXPECT_NE(refused.output.find("error: "), std::string::npos) << refused.output;
    EXPECT_NE(refused.output.find("foot-ground guidance weight must be within [0, 10]"),
              std::string::npos)
        << refused.output;
  }
  EXPECT_FALSE(fs::exists(dir_ / "never.motion"));
  EXPECT_FALSE(fs::exists(dir_ / "runs" / "bad"));
}

}  // namespace
}  // namespace dancerl
