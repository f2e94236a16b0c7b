// The policy job's messages: what goes out comes back the same, and what is wrong (another
// run, a bad checksum, a wrong shape, NaN) is refused with its kind.

#include "idl/wire/policy_wire.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/policy/serial_trainer.hpp"
#include "tests/policy/policy_test_util.hpp"

namespace dancerl::wire {
namespace {

struct PolicyWireTest : ::testing::Test {
  policy::ReferenceSet references = policy::testing::small_references();
  Matrix<float> real = *policy::reference_transitions(references);
  control::TrainingState state = policy::testing::tiny_state(real);
  policy::Rollout rollout = [&] {
    const auto prepared = *policy::prepare_references(*policy::testing::env_humanoid(), references);
    auto r = policy::collect_rollouts(state, policy::testing::env_humanoid(), policy::testing::env_config(),
                                      prepared, {.steps = 40, .max_episode_steps = 15}, 1, 1);
    return std::move(r->front());
  }();
  RolloutShape shape{rollout.observations.cols(), rollout.actions.cols(), physics::kAmpFeatureSize, 40};
};

TEST_F(PolicyWireTest, MotionCatalogRoundTripsExactly) {
  const msg::MotionCatalog c = make_motion_catalog("r", references);
  auto back = read_motion_catalog(c);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->size(), references.size());
  for (size_t i = 0; i < references.size(); ++i) {
    EXPECT_EQ(back->ids[i], references.ids[i]);
    EXPECT_EQ(back->clips[i].root_position, references.clips[i].root_position);
    EXPECT_EQ(back->clips[i].local_rotation, references.clips[i].local_rotation);
  }
  msg::MotionCatalog bad = c;
  bad.clips()[1].motion()[7] += 1e-3;
  EXPECT_FALSE(read_motion_catalog(bad));
}

TEST_F(PolicyWireTest, WeightsCarryTheModelAndTheWork) {
  PolicyWork work;
  work.version = 4;
  work.learner_id = "host:1@2";
  work.model = state.policy_model();
  work.rollout = {.steps = 40, .max_episode_steps = 15};
  msg::RolloutTask t;
  t.id(0);
  t.seed(99);
  work.tasks = {t};
  auto back = read_policy_weights(make_policy_weights("r", work));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->version, 4u);
  EXPECT_EQ(back->learner_id, "host:1@2");
  EXPECT_EQ(back->model.params, work.model.params);
  EXPECT_EQ(back->rollout.steps, 40);
  ASSERT_EQ(back->tasks.size(), 1u);
  EXPECT_EQ(back->tasks[0].seed(), 99u);
  msg::PolicyWeights corrupt = make_policy_weights("r", work);
  corrupt.model()[corrupt.model().size() / 2] ^= 0x40;
  EXPECT_FALSE(read_policy_weights(corrupt));
}

TEST_F(PolicyWireTest, RolloutRoundTripsAndIsChecked) {
  const msg::Rollout m = make_rollout("r", "L", "a:1", rollout);
  Refusal refusal;
  auto back = read_rollout(m, "r", shape, refusal);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->observations, rollout.observations);
  EXPECT_EQ(back->actions, rollout.actions);
  EXPECT_EQ(back->features, rollout.features);
  EXPECT_EQ(back->final_observations, rollout.final_observations);
  EXPECT_EQ(back->flags, rollout.flags);
  EXPECT_EQ(back->episodes, rollout.episodes);

  EXPECT_FALSE(read_rollout(m, "other", shape, refusal));
  EXPECT_EQ(refusal.kind, "run");
  msg::Rollout tampered = m;
  tampered.rewards()[3] = 0.5f;
  EXPECT_FALSE(read_rollout(tampered, "r", shape, refusal));
  EXPECT_EQ(refusal.kind, "checksum");
  msg::Rollout nan = m;
  nan.observations()[11] = std::nanf("");
  nan.checksum(rollout_checksum(nan));
  EXPECT_FALSE(read_rollout(nan, "r", shape, refusal));
  EXPECT_EQ(refusal.kind, "nan");
  msg::Rollout short_actions = m;
  short_actions.actions().pop_back();
  short_actions.checksum(rollout_checksum(short_actions));
  EXPECT_FALSE(read_rollout(short_actions, "r", shape, refusal));
  EXPECT_EQ(refusal.kind, "shape");
  RolloutShape other = shape;
  other.steps = 41;
  EXPECT_FALSE(read_rollout(m, "r", other, refusal));
  EXPECT_EQ(refusal.kind, "shape");
}

}  // namespace
}  // namespace dancerl::wire
