// The dance prior over real DDS (`launch local --style-weight`): the actors send the scored
// motion, the learner trains AMP's discriminator of the corpus's clean clips against it (a
// fresh prior's warm-up first), makes every sample's r_style an advantage, and saves the
// prior in its state and in runs/RUN/style.prior; a resumed run continues that prior (no
// second warm-up). A style weight out of range and a prior file that does not fit the motion
// layout are refused in one line before anything runs.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/control/dance_prior.hpp"
#include "storage/metrics_store/store.hpp"
#include "tests/integration/tiny_run.hpp"

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using testing::run_dancerl;

class StylePriorRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("dancerl_style_prior_run_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const std::string error = testing::make_tiny_assets(dir_);
    ASSERT_TRUE(error.empty()) << error;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  // `launch local` of the tiny model, 4 samples an iteration, with `options`.
  static testing::CommandResult launch(const std::string& options) {
    const std::string cmd =
        "launch local --actors 2 --samples-per-iter 4 --samples-per-track 2 --ddim-steps 8 "
        "--eval-every 0 --eval-windows 1 --learner-threads 1 --base " +
        (dir_ / "tiny.ckpt").string() + " --corpus " + (dir_ / "corpus").string() + " --domain " +
        std::to_string(20 + getpid() % 30) + " " + options;
    const fs::path cwd = fs::current_path();
    fs::current_path(dir_);
    const auto r = run_dancerl(cmd);
    fs::current_path(cwd);
    return r;
  }

  static fs::path dir_;
};
fs::path StylePriorRun::dir_;

double metric(const std::vector<std::pair<std::string, double>>& metrics, const std::string& name) {
  for (const auto& [key, value] : metrics)
    if (key == name) return value;
  return std::nan("");
}

TEST_F(StylePriorRun, BadStyleWeightAndAPriorOfAnotherLayoutAreRefusedInOneLine) {
  // A prior of 10 features per frame: the motion layout has 232.
  const std::string narrow = (dir_ / "narrow.prior").string();
  auto prior = control::new_dance_prior({}, 10, nn::Matrix<float>::Ones(4, 20), 1);
  ASSERT_TRUE(prior.has_value());
  ASSERT_TRUE(control::save_dance_prior(narrow, *prior).has_value());
  const std::string base = " --base " + (dir_ / "tiny.ckpt").string();
  const struct {
    std::string cmd, message;
  } cases[] = {
      {"launch local --iterations 1 --run bad" + base + " --style-weight 11",
       "the style weight (--style-weight) must be within [0, 10], got 11"},
      {"learner --run bad" + base + " --style-weight -1",
       "the style weight (--style-weight) must be within [0, 10], got -1"},
      {"launch local --iterations 1 --run bad" + base + " --style-weight 1 --style-prior " + narrow,
       narrow +
           ": the discriminator takes 20 inputs per transition; the motion layout has 2 x 232"},
      {"learner --run bad" + base + " --style-weight 1 --style-prior " + narrow,
       narrow + ": the discriminator takes 20 inputs"},
  };
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_);
  for (const auto& c : cases) {
    const auto r = run_dancerl(c.cmd);
    EXPECT_NE(r.exit_code, 0) << c.cmd;
    EXPECT_NE(r.output.find("dancerl: error: "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << "one line: " << r.output;
  }
  fs::current_path(cwd);
  EXPECT_FALSE(fs::exists(dir_ / "runs" / "bad")) << "a run started";
}

TEST_F(StylePriorRun, TheLearnerTrainsThePriorAndAResumedRunContinuesIt) {
  const std::string db = (dir_ / "style.db").string();
  const auto first = launch("--iterations 1 --run style --db " + db + " --style-weight 0.5");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const fs::path prior_file = dir_ / "runs" / "style" / "style.prior";
  auto after_one = control::load_dance_prior(prior_file.string(), 232);
  ASSERT_TRUE(after_one.has_value()) << after_one.error().message;
  const control::DancePriorConfig defaults;
  EXPECT_EQ(after_one->steps, defaults.warmup_steps + defaults.steps);

  const auto second =
      launch("--iterations 2 --resume --run style --db " + db + " --style-weight 0.5");
  ASSERT_EQ(second.exit_code, 0) << second.output;
  auto after_two = control::load_dance_prior(prior_file.string(), 232);
  ASSERT_TRUE(after_two.has_value()) << after_two.error().message;
  EXPECT_EQ(after_two->steps, defaults.warmup_steps + 2 * defaults.steps) << "no second warm-up";

  auto store = metrics_store::MetricsStore::open(db, {.read_only = true});
  ASSERT_TRUE(store.has_value()) << store.error().message;
  const auto iterations = store->iterations("style");
  ASSERT_TRUE(iterations.has_value());
  ASSERT_EQ(iterations->size(), 2u);
  for (size_t v = 0; v < 2; ++v) {
    const auto& m = (*iterations)[v].metrics;
    EXPECT_EQ(metric(m, "fallback_style"), 4) << "the style advantage of 4 samples, v" << v;
    const double r_style = metric(m, "mean_r_style");
    EXPECT_GE(r_style, 0.0);
    EXPECT_LE(r_style, 1.0);
    EXPECT_EQ(metric(m, "style_warmup_steps"), v == 0 ? defaults.warmup_steps : 0);
    EXPECT_GE(metric(m, "style_disc_accuracy"), 0.0);
    for (const auto& [reason, n] : (*iterations)[v].dropped) EXPECT_NE(reason, "no_motion");
  }
}

}  // namespace
}  // namespace dancerl
