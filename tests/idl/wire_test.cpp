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

// read_weights refuses sampler settings the actor's sampler would abort on (DDIM steps of
// T = 1000 or more, eta outside (0, 1], guidance outside [0, 100]) and accepts the learner's.
TEST(ReadWeights, SamplerSettingsTheActorCannotRunAreRefused) {
  WireModel model;
  model.config = config();
  model.motion_normalizer = motion::MinMaxNormalizer(Eigen::VectorXd::Constant(model.config.motion_channels, -1.0),
                                                     Eigen::VectorXd::Constant(model.config.motion_channels, 1.0));
  model.params.assign(static_cast<size_t>(diffusion::Denoiser<float>(model.config).parameter_count()), 0.01f);
  model.sampler = {.steps = 50, .eta = 1.0, .guidance = 2.0};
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

}  // namespace
}  // namespace dancerl::wire
