// wire::check_trajectory: each kind of bad trajectory is refused under its own name (the
// learner counts drops by it), a valid one passes, and the refusal names the task.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/diffusion/denoiser.hpp"
#include "idl/wire/wire.hpp"

namespace dancerl::wire {
namespace {

constexpr int kSteps = 3;

diffusion::DenoiserConfig config() { return diffusion::DenoiserConfig::tiny(); }

msg::Trajectory valid() {
  const diffusion::DenoiserConfig c = config();
  msg::Trajectory t;
  t.run_id("run");
  t.version(2);
  t.actor_id("host:7");
  t.task_id(5);
  t.track_id("t00");
  t.steps(kSteps);
  t.frames(static_cast<int32_t>(c.frames));
  t.channels(static_cast<int32_t>(c.motion_channels));
  std::vector<float> latents(static_cast<size_t>((kSteps + 1) * c.frames * c.motion_channels));
  for (size_t i = 0; i < latents.size(); ++i) latents[i] = std::sin(0.01f * static_cast<float>(i));
  t.latents(std::move(latents));
  t.log_probs(std::vector<double>(kSteps, -1.0));
  t.r_imit(0.5);
  t.r_anti(0.01);
  t.r_policy(0.4);
  t.checksum(trajectory_checksum(t));
  return t;
}

std::string refusal_kind(const msg::Trajectory& t, size_t max_floats = kMaxTrajectoryFloats) {
  const auto r = check_trajectory(t, "run", config(), kSteps, max_floats);
  return r ? r->kind : "accepted";
}

// A tiny model the weights topic can carry, sampling 50 guided steps.
WireModel tiny_model() {
  WireModel model;
  model.config = config();
  model.motion_normalizer = motion::MinMaxNormalizer(Eigen::VectorXd::Constant(model.config.motion_channels, -1.0),
                                                     Eigen::VectorXd::Constant(model.config.motion_channels, 1.0));
  model.params.assign(static_cast<size_t>(diffusion::Denoiser<float>(model.config).parameter_count()), 0.01f);
  model.sampler = {.steps = 50, .eta = 1.0, .guidance = 2.0};
  return model;
}

// read_weights refuses sampler settings the actor's sampler would abort on (DDIM steps of
// T = 1000 or more, eta outside (0, 1], guidance outside [0, 100]) and accepts the learner's.
TEST(ReadWeights, SamplerSettingsTheActorCannotRunAreRefused) {
  WireModel model = tiny_model();
  EXPECT_TRUE(read_weights(make_weights("run", 0, model, {})).has_value());
  for (const diffusion::SamplerConfig bad : {diffusion::SamplerConfig{.steps = 1000}, diffusion::SamplerConfig{.eta = 0},
                                             diffusion::SamplerConfig{.eta = 1.5}, diffusion::SamplerConfig{.guidance = 101}}) {
    model.sampler = bad;
    const auto r = read_weights(make_weights("run", 0, model, {}));
    ASSERT_FALSE(r.has_value()) << bad.steps << " " << bad.eta << " " << bad.guidance;
    EXPECT_NE(r.error().message.find("bad sampler settings"), std::string::npos) << r.error().message;
  }
}

TEST(CheckTrajectory, AValidTrajectoryPasses) { EXPECT_EQ(refusal_kind(valid()), "accepted"); }

TEST(CheckTrajectory, EachKindOfBadTrajectoryIsRefusedByName) {
  msg::Trajectory t = valid();
  t.run_id("other");
  t.checksum(trajectory_checksum(t));
  EXPECT_EQ(refusal_kind(t), "wrong_run");

  t = valid();
  t.latents().resize(t.latents().size() - 1);
  t.checksum(trajectory_checksum(t));
  EXPECT_EQ(refusal_kind(t), "shape");

  t = valid();
  t.log_probs().pop_back();
  t.checksum(trajectory_checksum(t));
  EXPECT_EQ(refusal_kind(t), "shape");

  t = valid();
  t.steps(kSteps + 1);
  t.checksum(trajectory_checksum(t));
  EXPECT_EQ(refusal_kind(t), "shape");

  t = valid();
  t.latents()[11] += 1;  // after the checksum
  EXPECT_EQ(refusal_kind(t), "checksum");

  t = valid();
  t.latents()[11] = std::nanf("");
  t.checksum(trajectory_checksum(t));
  EXPECT_EQ(refusal_kind(t), "nan");

  t = valid();
  t.r_imit(std::numeric_limits<double>::infinity());
  t.checksum(trajectory_checksum(t));
  EXPECT_EQ(refusal_kind(t), "nan");
}

// More latent values than the bound: refused before the shape is even looked at (the
// real bound is 64 Mi floats; a small one keeps the test fast).
TEST(CheckTrajectory, AnOversizedPayloadIsRefusedAsOversized) {
  const msg::Trajectory t = valid();
  EXPECT_EQ(refusal_kind(t, t.latents().size()), "accepted");
  EXPECT_EQ(refusal_kind(t, t.latents().size() - 1), "oversized");
  const auto r = check_trajectory(t, "run", config(), kSteps, 100);
  ASSERT_TRUE(r.has_value());
  EXPECT_NE(r->detail.find("task 5"), std::string::npos) << r->detail;
  EXPECT_NE(r->detail.find("host:7"), std::string::npos) << r->detail;
  EXPECT_GE(kMaxTrajectoryFloats, size_t{64} << 20);
}

// The trajectory codec: what the actor makes of its data is what the learner and the
// evaluator read back, field for field and latent for latent, and it is the message the
// fields describe (valid() packs the same numbers by hand).
TrajectoryData data_of_valid() {
  const msg::Trajectory t = valid();
  TrajectoryData d;
  d.run_id = "run";
  d.version = 2;
  d.actor_id = "host:7";
  d.task_id = 5;
  d.track_id = "t00";
  const size_t per = static_cast<size_t>(t.frames() * t.channels());
  for (size_t k = 0; k <= kSteps; ++k) {
    Matrix<float> m(t.frames(), t.channels());
    std::copy_n(t.latents().data() + k * per, per, m.data());
    d.latents.push_back(m);
  }
  d.log_probs = t.log_probs();
  d.r_imit = 0.5;
  d.r_anti = 0.01;
  d.r_policy = 0.4;
  return d;
}

TEST(TrajectoryCodec, RoundTripFieldForField) {
  TrajectoryData d = data_of_valid();
  d.learner_id = 0xfeedULL;
  d.start_frame = 45;
  d.seed = 1ULL << 60;
  d.failed = true;
  d.metrics = {{"penetration_rate", 12.5}, {"magnitude", 0.25}};
  d.sample_seconds = 1.5;
  d.score_seconds = 0.75;
  d.publish_seconds = 0.01;
  const msg::Trajectory t = make_trajectory(d);
  EXPECT_EQ(t.steps(), kSteps);
  EXPECT_EQ(t.frames(), config().frames);
  EXPECT_EQ(t.channels(), config().motion_channels);
  EXPECT_EQ(t.checksum(), trajectory_checksum(t));
  const auto back = read_trajectory(t, "run", config(), kSteps);
  ASSERT_TRUE(back.has_value()) << back.error().detail;
  EXPECT_EQ(back->run_id, "run");
  EXPECT_EQ(back->version, 2u);
  EXPECT_EQ(back->learner_id, 0xfeedULL);
  EXPECT_EQ(back->actor_id, "host:7");
  EXPECT_EQ(back->task_id, 5u);
  EXPECT_EQ(back->track_id, "t00");
  EXPECT_EQ(back->start_frame, 45);
  EXPECT_EQ(back->seed, 1ULL << 60);
  ASSERT_EQ(back->latents.size(), d.latents.size());
  for (size_t k = 0; k < d.latents.size(); ++k)
    EXPECT_TRUE(back->latents[k] == d.latents[k]) << "step " << k;
  EXPECT_EQ(back->log_probs, d.log_probs);
  EXPECT_EQ(back->r_imit, 0.5);
  EXPECT_EQ(back->r_anti, 0.01);
  EXPECT_EQ(back->r_policy, 0.4);
  EXPECT_TRUE(back->failed);
  EXPECT_EQ(back->metrics, d.metrics);
  EXPECT_EQ(back->sample_seconds, 1.5);
  EXPECT_EQ(back->score_seconds, 0.75);
  EXPECT_EQ(back->publish_seconds, 0.01);
}

TEST(TrajectoryCodec, TheScoredMotionTravelsCheckedAndInTheChecksum) {
  TrajectoryData d = data_of_valid();
  motion::Motion m;
  m.root_position = motion::RowMatrixXd::Constant(config().frames, 3, 0.25);
  m.local_rotation = motion::RowMatrixXd::Constant(config().frames, 72, -0.5);
  m.root_position(3, 2) = 0.875;
  d.motion = motion_rows(m);
  ASSERT_EQ(d.motion.cols(), kMotionRowWidth);
  const msg::Trajectory t = make_trajectory(d);
  EXPECT_NE(t.checksum(), make_trajectory(data_of_valid()).checksum());
  const auto back = read_trajectory(t, "run", config(), kSteps);
  ASSERT_TRUE(back.has_value()) << back.error().detail;
  EXPECT_TRUE(back->motion == d.motion);
  const motion::Motion again = motion_from_rows(back->motion);
  EXPECT_EQ(again.root_position, m.root_position);
  EXPECT_EQ(again.local_rotation, m.local_rotation);
  // A motion of another length is a shape; a changed value breaks the checksum.
  msg::Trajectory short_motion = t;
  short_motion.motion().resize(t.motion().size() - kMotionRowWidth);
  EXPECT_EQ(read_trajectory(short_motion, "run", config(), kSteps).error().kind, "shape");
  msg::Trajectory changed = t;
  changed.motion()[7] += 1.0f;
  EXPECT_EQ(read_trajectory(changed, "run", config(), kSteps).error().kind, "checksum");
}

// The actor's score gradient: one value per parameter, carried checked and in the checksum;
// another count is a shape, a non-finite value is "nan", a changed value breaks the checksum.
TEST(TrajectoryCodec, TheScoreGradientTravelsCheckedAndInTheChecksum) {
  TrajectoryData d = data_of_valid();
  const auto parameters =
      static_cast<size_t>(diffusion::Denoiser<float>(config()).parameter_count());
  d.score_gradient.assign(parameters, 0.0f);
  for (size_t i = 0; i < parameters; ++i) d.score_gradient[i] = std::cos(0.5f * static_cast<float>(i));
  d.score_steps = kSteps - 1;
  const msg::Trajectory t = make_trajectory(d);
  EXPECT_NE(t.checksum(), make_trajectory(data_of_valid()).checksum());
  const auto back = read_trajectory(t, "run", config(), kSteps);
  ASSERT_TRUE(back.has_value()) << back.error().detail;
  EXPECT_EQ(back->score_gradient, d.score_gradient);
  EXPECT_EQ(back->score_steps, kSteps - 1);
  EXPECT_TRUE(read_trajectory(make_trajectory(data_of_valid()), "run", config(), kSteps)
                  ->score_gradient.empty());

  TrajectoryData short_one = d;
  short_one.score_gradient.pop_back();
  const auto shape = read_trajectory(make_trajectory(short_one), "run", config(), kSteps);
  ASSERT_FALSE(shape.has_value());
  EXPECT_EQ(shape.error().kind, "shape");
  EXPECT_NE(shape.error().detail.find("score gradient"), std::string::npos) << shape.error().detail;
  for (const int steps : {0, kSteps + 1}) {  // over no steps, or more than the chain has
    TrajectoryData other = d;
    other.score_steps = steps;
    EXPECT_EQ(read_trajectory(make_trajectory(other), "run", config(), kSteps).error().kind, "shape")
        << steps;
  }
  msg::Trajectory steps_changed = t;
  steps_changed.score_steps(1);
  EXPECT_EQ(read_trajectory(steps_changed, "run", config(), kSteps).error().kind, "checksum");
  TrajectoryData nan = d;
  nan.score_gradient[3] = std::nanf("");
  EXPECT_EQ(read_trajectory(make_trajectory(nan), "run", config(), kSteps).error().kind, "nan");
  msg::Trajectory changed = t;
  changed.score_gradient()[9] += 1.0f;
  EXPECT_EQ(read_trajectory(changed, "run", config(), kSteps).error().kind, "checksum");
  EXPECT_EQ(read_trajectory(t, "run", config(), kSteps, parameters - 1).error().kind, "oversized");
}

// The weights' score steps travel, and a count beyond the chain's steps is refused.
TEST(ReadWeights, ScoreStepsTravelAndMoreThanTheChainsStepsAreRefused) {
  WireModel model = tiny_model();
  model.score_steps = 40;
  const auto read = read_weights(make_weights("run", 0, model, {}));
  ASSERT_TRUE(read.has_value()) << read.error().message;
  EXPECT_EQ(read->score_steps, 40);
  model.score_steps = 51;
  const auto refused = read_weights(make_weights("run", 0, model, {}));
  ASSERT_FALSE(refused.has_value());
  EXPECT_NE(refused.error().message.find("51 score steps of a 50-step chain"), std::string::npos)
      << refused.error().message;
}

TEST(TrajectoryCodec, TheMessageIsTheHandPackedOne) {
  const msg::Trajectory by_hand = valid();
  const msg::Trajectory made = make_trajectory(data_of_valid());
  EXPECT_EQ(made.latents(), by_hand.latents());
  EXPECT_EQ(made.checksum(), by_hand.checksum());
  EXPECT_TRUE(made == by_hand);
}

TEST(TrajectoryCodec, AMalformedMessageIsRefusedNotRead) {
  msg::Trajectory t = make_trajectory(data_of_valid());
  t.latents().pop_back();  // one value short of (K+1) x F x C
  t.checksum(trajectory_checksum(t));
  auto r = read_trajectory(t, "run", config(), kSteps);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, "shape");
  EXPECT_NE(r.error().detail.find("task 5"), std::string::npos) << r.error().detail;

  t = make_trajectory(data_of_valid());
  t.log_probs()[1] = 7;  // after the checksum
  r = read_trajectory(t, "run", config(), kSteps);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, "checksum");

  // A chain of another length than the weights' DDIM steps.
  r = read_trajectory(make_trajectory(data_of_valid()), "run", config(), kSteps + 1);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, "shape");

  TrajectoryData empty = data_of_valid();
  empty.latents.clear();  // no chain at all
  r = read_trajectory(make_trajectory(empty), "run", config(), kSteps);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, "shape");
}

TEST(TrajectoryCodec, AcceptedSampleKeepsTheScoresWithoutTheChain) {
  TrajectoryData d = data_of_valid();
  d.metrics = {{"pfc", 3.0}};
  d.start_frame = 15;
  d.seed = 99;
  d.sample_seconds = 2;
  const msg::AcceptedSample a = make_accepted_sample(d, 1.7e9);
  EXPECT_EQ(a.received_unix_s(), 1.7e9);
  const TrajectoryData back = read_accepted_sample(a);
  EXPECT_EQ(back.task_id, 5u);
  EXPECT_EQ(back.actor_id, "host:7");
  EXPECT_EQ(back.track_id, "t00");
  EXPECT_EQ(back.start_frame, 15);
  EXPECT_EQ(back.seed, 99u);
  EXPECT_EQ(back.r_imit, 0.5);
  EXPECT_EQ(back.r_anti, 0.01);
  EXPECT_EQ(back.r_policy, 0.4);
  EXPECT_EQ(back.metrics, d.metrics);
  EXPECT_EQ(back.sample_seconds, 2);
  EXPECT_TRUE(back.latents.empty());
}

}  // namespace
}  // namespace dancerl::wire
