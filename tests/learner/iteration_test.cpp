// learner/iteration: the steps of an iteration without a bus. The collection accepts the first
// valid trajectory of each task and drops every other under its kind (counted per version,
// per run and per actor); the tasks of a version are the same for the same seed; the
// advantages follow the options (alpha, beta, the imitation source).

#include "learner/iteration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/diffusion/denoiser.hpp"
#include "idl/wire/wire.hpp"

namespace dancerl::learner {
namespace {

constexpr int kSteps = 3;

struct Fixture {
  LearnerOptions o;
  RlState rl;
  Music music;
  std::vector<msg::Task> tasks;
  Fixture() {
    o.run = "r";
    o.samples_per_iter = 2;
    o.samples_per_track = 1;
    o.ddim_steps = kSteps;
    rl.run_id = "r";
    rl.version = 4;
    rl.learner_id = 77;
    rl.model.config = diffusion::DenoiserConfig::tiny();
    for (const char* id : {"a", "b"}) {
      music.train.push_back(id);
      Matrix<float> f(330, diffusion::kMusicChannels);
      for (nn::Index i = 0; i < f.size(); ++i) f.data()[i] = 0.001f * static_cast<float>(i % 997);
      music.features[id] = f;
    }
    tasks = make_tasks(music, o, 9, rl.version);
  }
  // A valid trajectory of task `task` as an actor publishes it.
  wire::TrajectoryData data(uint32_t task, double r_imit) const {
    wire::TrajectoryData d;
    d.run_id = "r";
    d.version = rl.version;
    d.learner_id = rl.learner_id;
    d.actor_id = "host:1";
    d.task_id = task;
    d.track_id = tasks[task].track_id();
    d.start_frame = tasks[task].start_frame();
    d.seed = tasks[task].seed();
    for (int k = 0; k <= kSteps; ++k)
      d.latents.push_back(Matrix<float>::Constant(rl.model.config.frames,
                                                  rl.model.config.motion_channels, 0.1f * k));
    d.log_probs.assign(kSteps, -2.0);
    d.r_imit = r_imit;
    d.r_anti = 0.5;
    d.metrics = {{"penetration_rate", 40.0 + task}};
    return d;
  }
};

TEST(MakeTasks, SamplesPerIterWindowsOfTheTrainingTracksSameForTheSameSeed) {
  Fixture f;
  ASSERT_EQ(f.tasks.size(), 2u);
  for (uint32_t i = 0; i < 2; ++i) {
    EXPECT_EQ(f.tasks[i].id(), i);
    EXPECT_EQ(f.tasks[i].start_frame() % 15, 0);
    EXPECT_LE(f.tasks[i].start_frame() + 150, 330);
  }
  EXPECT_NE(f.tasks[0].track_id(), f.tasks[1].track_id()) << "one sample per track: both tracks";
  const std::vector<msg::Task> again = make_tasks(f.music, f.o, 9, f.rl.version);
  EXPECT_TRUE(again == f.tasks);
  const std::vector<msg::Task> other = make_tasks(f.music, f.o, 10, f.rl.version);
  EXPECT_NE(other[0].seed(), f.tasks[0].seed());
}

TEST(Collection, FirstValidTrajectoryOfEachTaskCountsEveryOtherIsDroppedByKind) {
  Fixture f;
  RewardTerms terms(f.o, f.rl);
  DropLog log;
  Collection c(f.o, f.rl, f.music, terms, f.tasks, log);
  EXPECT_TRUE(c.offer(wire::make_trajectory(f.data(0, 0.25))));
  EXPECT_FALSE(c.offer(wire::make_trajectory(f.data(0, 0.9))));  // the task again

  wire::TrajectoryData stale = f.data(1, 0.3);
  stale.version = 3;
  EXPECT_FALSE(c.offer(wire::make_trajectory(stale)));
  wire::TrajectoryData other = f.data(1, 0.3);
  other.learner_id = 78;
  other.actor_id = "host:2";
  EXPECT_FALSE(c.offer(wire::make_trajectory(other)));
  msg::Trajectory corrupt = wire::make_trajectory(f.data(1, 0.3));
  corrupt.latents()[5] += 1;  // after the checksum
  EXPECT_FALSE(c.offer(corrupt));
  wire::TrajectoryData moved = f.data(1, 0.3);
  moved.start_frame += 15;
  EXPECT_FALSE(c.offer(wire::make_trajectory(moved)));
  EXPECT_FALSE(c.complete());
  EXPECT_EQ(c.accepted(), 1u);

  EXPECT_TRUE(c.offer(wire::make_trajectory(f.data(1, 0.75))));
  EXPECT_TRUE(c.complete());
  const std::map<std::string, int64_t> expected = {
      {"checksum", 1}, {"duplicate", 1}, {"stale", 1}, {"unknown_music", 1}, {"wrong_learner", 1}};
  EXPECT_EQ(c.dropped(), expected);
  EXPECT_EQ(log.total, expected);
  EXPECT_EQ(log.by_actor.at("host:1"), 4);
  EXPECT_EQ(log.by_actor.at("host:2"), 1);

  // The accepted samples, by task: the first of task 0, the chain and the window's music.
  ASSERT_EQ(c.samples().size(), 2u);
  EXPECT_EQ(c.samples()[0].r_imit, 0.25);
  EXPECT_EQ(c.samples()[1].r_imit, 0.75);
  EXPECT_EQ(c.samples()[1].latents.size(), static_cast<size_t>(kSteps + 1));
  EXPECT_FLOAT_EQ(c.samples()[1].latents[2](7, 3), 0.2f);
  const Matrix<float>& music = f.music.features.at(f.tasks[1].track_id());
  EXPECT_TRUE(c.samples()[1].music ==
              music.middleRows(f.tasks[1].start_frame(), f.rl.model.config.frames));
  EXPECT_EQ(c.sample_metrics()[1], (NamedValues{{"penetration_rate", 41.0}}));
  EXPECT_EQ(c.accepted_samples()[1].task_id(), 1u);
}

TEST(Collection, ATermsMetricMissingDropsTheTrajectory) {
  Fixture f;
  f.o.contact_weight = 0.5;  // needs self_contact_force
  RewardTerms terms(f.o, f.rl);
  DropLog log;
  Collection c(f.o, f.rl, f.music, terms, f.tasks, log);
  EXPECT_FALSE(c.offer(wire::make_trajectory(f.data(0, 0.25))));
  EXPECT_EQ(c.dropped().at("no_self_contact_metric"), 1);
}

TEST(Collection, AStyleWeightNeedsTheScoredMotionAndAddsItsAdvantage) {
  Fixture f;
  f.o.style_weight = 0.5;
  f.o.alpha = 0.0;
  f.o.beta = 0.0;
  RewardTerms terms(f.o, f.rl);
  DropLog log;
  Collection c(f.o, f.rl, f.music, terms, f.tasks, log);
  EXPECT_FALSE(c.offer(wire::make_trajectory(f.data(0, 0.25)))) << "no motion";
  EXPECT_EQ(c.dropped().at("no_motion"), 1);
  const nn::Index frames = f.rl.model.config.frames;
  for (uint32_t task = 0; task < 2; ++task) {
    wire::TrajectoryData d = f.data(task, 0.25);
    d.motion = Matrix<float>::Constant(frames, wire::kMotionRowWidth, 0.01f * task);
    ASSERT_TRUE(c.offer(wire::make_trajectory(d))) << task;
  }
  ASSERT_EQ(c.motions().size(), 2u);
  EXPECT_EQ(c.motions()[1](frames - 1, wire::kMotionRowWidth - 1), 0.01f);
  // The learner's r_style of each sample: 0.8 and 0.6, one per track, normalized with the
  // batch's statistics (mean 0.7, std 0.1) to +1 and -1, times the style weight.
  c.add_metric(0, "r_style", 0.8);
  c.add_metric(1, "r_style", 0.6);
  const Advantages a = advantages(f.o, f.rl, c.samples(), c.sample_metrics(), terms);
  ASSERT_EQ(a.values.size(), 2u);
  EXPECT_NEAR(a.values[0], 0.5, 1e-5);
  EXPECT_NEAR(a.values[1], -0.5, 1e-5);
  EXPECT_EQ(terms.extra[3].fallbacks, 2);
  terms.save_to(f.rl);
  EXPECT_EQ(f.rl.style_buffers.size(), 2u);
}

// The actor's score gradient goes into the sample the step weights by its advantage, unless
// the learner replays every chain (--replay-gradients) or it sums other steps than the
// learner's (weights of another --skip-final-steps); a gradient of another size is a shape.
TEST(Collection, TheScoreGradientIsKeptUnlessTheLearnerReplays) {
  const auto parameters =
      static_cast<size_t>(diffusion::Denoiser<float>(diffusion::DenoiserConfig::tiny()).parameter_count());
  for (const bool replay : {false, true}) {
    Fixture f;
    f.o.replay_gradients = replay;
    RewardTerms terms(f.o, f.rl);
    DropLog log;
    Collection c(f.o, f.rl, f.music, terms, f.tasks, log);
    wire::TrajectoryData d = f.data(0, 0.25);
    d.score_steps = kSteps;
    d.score_gradient.assign(parameters - 1, 0.5f);
    EXPECT_FALSE(c.offer(wire::make_trajectory(d)));
    EXPECT_EQ(c.dropped().at("shape"), 1);
    d.score_gradient.assign(parameters, 0.5f);
    ASSERT_TRUE(c.offer(wire::make_trajectory(d)));
    wire::TrajectoryData other_steps = f.data(1, 0.75);
    other_steps.score_gradient.assign(parameters, 0.25f);
    other_steps.score_steps = kSteps - 1;  // not the learner's: replayed
    ASSERT_TRUE(c.offer(wire::make_trajectory(other_steps)));
    EXPECT_EQ(c.samples()[0].score_gradient.size(), replay ? 0u : parameters) << replay;
    EXPECT_TRUE(c.samples()[1].score_gradient.empty());
  }
}

// A count or rate that is not positive is refused naming the option and its value (not a
// list of every option that could be wrong).
TEST(CheckLearnerOptions, ANonPositiveSettingIsNamedWithItsValue) {
  Fixture f;
  f.o.samples_per_track = 0;
  auto refused = check_learner_options(f.o);
  ASSERT_FALSE(refused.has_value());
  EXPECT_EQ(refused.error().message, "learner: --samples-per-track must be a positive number, got 0");
  Fixture g;
  g.o.learning_rate = std::numeric_limits<double>::infinity();
  refused = check_learner_options(g.o);
  ASSERT_FALSE(refused.has_value());
  EXPECT_EQ(refused.error().message, "learner: --lr must be a positive number, got inf");
}

TEST(CheckLearnerOptions, AStyleWeightOutOfRangeOrAPriorWithoutOneIsRefused) {
  Fixture f;
  for (const double w : {-0.5, 10.5, std::nan("")}) {
    f.o.style_weight = w;
    const auto refused = check_learner_options(f.o);
    ASSERT_FALSE(refused.has_value()) << w;
    EXPECT_NE(
        refused.error().message.find("the style weight (--style-weight) must be within [0, 10]"),
        std::string::npos)
        << refused.error().message;
  }
  f.o.style_weight = 10;
  EXPECT_TRUE(check_learner_options(f.o).has_value());
  f.o.style_weight = 0;
  f.o.style_prior = "style.prior";
  EXPECT_FALSE(check_learner_options(f.o).has_value());
}

TEST(Advantages, ImitationFromPenetrationAndTheWeights) {
  Fixture f;
  f.o.imitation = "penetration";  // r_imit is minus penetration_rate
  f.o.alpha = 2.0;
  f.o.beta = 0.0;
  RewardTerms terms(f.o, f.rl);
  DropLog log;
  Collection c(f.o, f.rl, f.music, terms, f.tasks, log);
  ASSERT_TRUE(c.offer(wire::make_trajectory(f.data(0, 0.25))));
  ASSERT_TRUE(c.offer(wire::make_trajectory(f.data(1, 0.75))));
  EXPECT_EQ(c.samples()[0].r_imit, -40.0);
  EXPECT_EQ(c.samples()[1].r_imit, -41.0);
  const Advantages a = advantages(f.o, f.rl, c.samples(), c.sample_metrics(), terms);
  ASSERT_EQ(a.values.size(), 2u);
  EXPECT_EQ(a.r_imit, (std::vector<double>{-40.0, -41.0}));
  // One sample per track: each normalized with the batch's statistics (mean -40.5, std 0.5),
  // so A_imit = +1 and -1, times alpha.
  EXPECT_EQ(a.fallback_imit, 2);
  EXPECT_NEAR(a.values[0], 2.0, 1e-5);
  EXPECT_NEAR(a.values[1], -2.0, 1e-5);
}

}  // namespace
}  // namespace dancerl::learner
