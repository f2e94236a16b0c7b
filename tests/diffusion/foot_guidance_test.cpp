// The foot-ground guidance against hand values (its step on the root height of a body
// standing 5 cm above the floor), what it leaves alone (no foot down: a jump), the contact
// hold on a sliding dance, and what makes a guided chain usable by the policy gradient: its
// recorded log-probabilities equal their replay exactly (the mean shifts stored with the
// chain), they are not the unguided chain's, and the gradient of the replayed log-probability
// matches central differences with the shifts held as data.

#include "core/diffusion/foot_guidance.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/diffusion/sampler.hpp"
#include "core/motion/edge_frame.hpp"
#include "core/motion/fk.hpp"
#include "tests/diffusion/diffusion_test_util.hpp"

namespace dancerl::diffusion {
namespace {

using nn::Buffer;
using testing::jittered_params;
using testing::Md;
using testing::Mf;
using testing::random_matrix;
using testing::tiny_config;

// Every channel in [-2, 2]: x = frame / 2, so dG/dx = 2 dG/dframe.
motion::MinMaxNormalizer wide_normalizer() {
  return motion::MinMaxNormalizer(Eigen::VectorXd::Constant(151, -2.0),
                                  Eigen::VectorXd::Constant(151, 2.0));
}

// `frames` EDGE frames of the rest pose (identity rotations) with the pelvis at its rest height
// plus `lift` m, every contact label `label` (denormalized).
motion::RowMatrixXd standing_frames(int frames, double lift, double label,
                                    const motion::Skeleton& skeleton) {
  motion::RowMatrixXd f = motion::RowMatrixXd::Zero(frames, 151);
  for (int t = 0; t < frames; ++t) {
    f.block(t, 0, 1, 4).setConstant(label);
    f(t, 4 + 2) = skeleton.offsets(0, 2) + lift;
    for (int j = 0; j < motion::kNumJoints; ++j) {
      f(t, 7 + 6 * j + 0) = 1.0;  // first column (1, 0, 0)
      f(t, 7 + 6 * j + 4) = 1.0;  // second column (0, 1, 0)
    }
  }
  return f;
}

Mf normalized(const motion::RowMatrixXd& frames, const motion::MinMaxNormalizer& n) {
  return n.normalize(frames).cast<float>();
}

TEST(FootGuidance, StandingHeightsAreTheRestPoseAboveTheSoles) {
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  const FootGuidance guidance(skeleton, wide_normalizer(), {.weight = 1});
  // skeleton.hpp's table: ankles 0.039 H = 0.0663 m, feet 0.013 H = 0.0221 m.
  EXPECT_NEAR(guidance.standing_heights()[0], 0.0663, 1e-4);
  EXPECT_NEAR(guidance.standing_heights()[1], 0.0663, 1e-4);
  EXPECT_NEAR(guidance.standing_heights()[2], 0.0221, 1e-4);
  EXPECT_NEAR(guidance.standing_heights()[3], 0.0221, 1e-4);
}

// Rest pose lifted by 5 cm, all 4 labels down: G = 4 (0.05)^2 = 0.01 per frame, and dG/d root
// height = 2 * 4 * 0.05 = 0.4; in the normalized space (x 2) 0.8, so with w = 0.025 the root
// height channel steps by -0.02, i.e. -4 cm of the frame (x 2 again): 4 cm of the 5 back
// down; the contact channels do not move.
TEST(FootGuidance, StepOnTheRootHeightAgreesWithAHandComputation) {
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  const motion::MinMaxNormalizer n = wide_normalizer();
  const FootGuidance guidance(skeleton, n, {.weight = 0.025});
  const Mf x0 = normalized(standing_frames(3, 0.05, 1.0, skeleton), n);
  EXPECT_NEAR(guidance.energy(x0), 3 * 0.01, 1e-6);
  Mf dx0;
  guidance.prediction_step(x0, dx0);
  ASSERT_EQ(dx0.rows(), 3);
  ASSERT_EQ(dx0.cols(), 151);
  for (Index t = 0; t < 3; ++t) {
    EXPECT_NEAR(dx0(t, 6), -0.02, 1e-6) << "frame " << t;
    EXPECT_NEAR(dx0(t, 4), 0.0, 1e-7);  // root x, y: heights do not depend on them
    EXPECT_NEAR(dx0(t, 5), 0.0, 1e-7);
    for (int c = 0; c < 4; ++c) EXPECT_EQ(dx0(t, c), 0.0f);
  }
  const Mf stepped = x0 + dx0;
  EXPECT_LT(guidance.energy(stepped), 0.1 * guidance.energy(x0));
}

// Labels below the threshold (a jump, or a foot the model lifted): no pull at all.
TEST(FootGuidance, NoFootDownNoStep) {
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  const motion::MinMaxNormalizer n = wide_normalizer();
  const FootGuidance guidance(skeleton, n, {.weight = 1, .contact_threshold = 0.95});
  const Mf x0 = normalized(standing_frames(4, 0.30, 0.9, skeleton), n);
  Mf dx0;
  guidance.prediction_step(x0, dx0);
  EXPECT_EQ(dx0.cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_EQ(guidance.energy(x0), 0.0);
}

TEST(FootGuidance, ConfigCheckNamesWhatIsWrong) {
  EXPECT_TRUE(check_foot_guidance({.weight = 0}));
  EXPECT_TRUE(check_foot_guidance({.weight = kMaxFootGuidance}));
  auto bad = check_foot_guidance({.weight = -1});
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("guidance weight"), std::string::npos) << bad.error().message;
  EXPECT_FALSE(check_foot_guidance({.weight = kMaxFootGuidance * 2}));
  EXPECT_FALSE(check_foot_guidance({.weight = std::nan("")}));
  EXPECT_FALSE(check_foot_guidance({.weight = 1, .contact_threshold = 1.0}));
}

// A dance that slides 1 cm per frame along x with both feet down on frames 10-49: held, the
// feet stand still inside the hold (frames 16-43, beyond the easing's reach of its ends), the
// root carries the whole slide away (-39 cm from then on, so nothing jumps back), and its
// velocity eases in and out instead of stepping by 1 cm a frame in one frame.
TEST(FootGuidance, HoldContactsStopsSkatingWhileTheLabelsSayDown) {
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  constexpr int kDance = 60;
  motion::Motion m;
  m.fps = 30;
  m.root_position = motion::RowMatrixXd::Zero(kDance, 3);
  m.local_rotation = motion::RowMatrixXd::Zero(kDance, 72);
  for (int t = 0; t < kDance; ++t) {
    m.root_position(t, 0) = 0.01 * t;
    m.root_position(t, 2) = skeleton.offsets(0, 2);
  }
  motion::RowMatrixXd contacts = motion::RowMatrixXd::Zero(kDance, 4);
  contacts.middleRows(10, 40).setConstant(1.0);
  hold_contacts(m, contacts, skeleton);
  const motion::RowMatrixXd p = motion::joint_positions(m, skeleton);
  for (int t = 17; t <= 43; ++t) {
    EXPECT_NEAR(p(t, 3 * motion::kLeftFoot), p(16, 3 * motion::kLeftFoot), 1e-12) << "frame " << t;
    EXPECT_NEAR(p(t, 3 * motion::kRightFoot), p(16, 3 * motion::kRightFoot), 1e-12) << "frame " << t;
  }
  for (int t = 56; t < kDance; ++t) EXPECT_NEAR(m.root_position(t, 0), 0.01 * t - 0.39, 1e-12);
  double largest = 0;  // the root's largest second difference (m a frame a frame)
  for (int t = 1; t + 1 < kDance; ++t)
    largest = std::max(largest, std::abs(m.root_position(t + 1, 0) - 2 * m.root_position(t, 0) +
                                         m.root_position(t - 1, 0)));
  EXPECT_GT(largest, 0.0);
  EXPECT_LT(largest, 0.25 * 0.01);  // a hold without easing: 0.01, at its start and its end
  EXPECT_NEAR(m.root_position(kDance - 1, 2), skeleton.offsets(0, 2), 1e-15);  // heights untouched
}

constexpr Index kFrames = 8;

// A prediction-dependent guide, as the foot guidance is: dx0 = -0.3 x0 on a few channels.
template <class T>
void toy_guide(int, const nn::Matrix<T>& x0, nn::Matrix<T>& dx0) {
  dx0.setZero(x0.rows(), x0.cols());
  dx0.middleCols(4, 8) = T(-0.3) * x0.middleCols(4, 8);
}

TEST(FootGuidance, GuidedChainReplaysItsLogProbsExactly) {
  const Denoiser<float> model(tiny_config(kFrames));
  const Buffer<float> params = jittered_params<float>(model.layout(), 3);
  nn::ThreadPool pool(2);
  Sampler<float> sampler(model, pool, SamplerConfig{.steps = 10});
  const Mf music = random_matrix(2 * kFrames, kMusicChannels, 4).cast<float>();
  SampleOptions<float> options;
  options.guide = toy_guide<float>;
  const Chain<float> guided = sampler.sample(params, music, 11, options);
  ASSERT_EQ(guided.mean_shifts.size(), 10u);
  EXPECT_GT(guided.mean_shifts.back().cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_EQ(sampler.log_probs(params, guided, music), guided.log_probs);
  Buffer<float> grads = model.layout().zeros<float>();
  EXPECT_EQ(sampler.log_prob_gradient(params, guided, music, std::vector<double>{1.0, -1.0}, grads),
            guided.log_probs);
  // Replayed without its shifts the chain is another policy's: other log-probabilities.
  Chain<float> stripped = guided;
  stripped.mean_shifts.clear();
  EXPECT_NE(sampler.log_probs(params, stripped, music), guided.log_probs);
  // Guidance changes the sample (the same seed, unguided).
  const Chain<float> plain = sampler.sample(params, music, 11);
  EXPECT_TRUE(plain.mean_shifts.empty());
  EXPECT_NE(plain.sample(), guided.sample());
}

TEST(FootGuidance, GuidedLogProbGradientMatchesFiniteDifferences) {
  const Denoiser<double> model(tiny_config(kFrames));
  Buffer<double> params = jittered_params<double>(model.layout(), 9);
  nn::ThreadPool pool(2);
  Sampler<double> sampler(model, pool, SamplerConfig{.steps = 3});
  const Md music = random_matrix(2 * kFrames, kMusicChannels, 10);
  SampleOptions<double> options;
  options.guide = toy_guide<double>;
  const Chain<double> chain = sampler.sample(params, music, 5, options);
  ASSERT_EQ(chain.mean_shifts.size(), 3u);
  testing::check_chain_gradient(sampler, model.layout(), params, chain, music, {1.5, -0.7});
}

}  // namespace
}  // namespace dancerl::diffusion
