// evaluator/intake: what the evaluator makes of the topics, without a bus. Weights are queued
// for evaluation every --eval-every versions and at --exit-after-version; a trajectory of the
// open version is a sample row at once (its scores read through the wire codec), a malformed
// one is refused and counted; a second learner under the run's id is refused.

#include "evaluator/intake.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/support/tiny_wire_model.hpp"

namespace dancerl::evaluator {
namespace {

using namespace std::chrono_literals;
constexpr int kSteps = 4;

msg::Weights weights(uint32_t version, uint64_t learner_id) {
  const wire::WireModel model = testing::tiny_wire_model(kSteps);
  std::vector<msg::Task> tasks(2);
  for (uint32_t i = 0; i < 2; ++i) {
    tasks[i].id(i);
    tasks[i].track_id("t" + std::to_string(i));
    tasks[i].start_frame(static_cast<int32_t>(15 * i));
    tasks[i].seed(100 + i);
  }
  msg::Weights w = wire::make_weights("run", version, model, std::move(tasks));
  w.learner_id(learner_id);
  return w;
}

msg::Trajectory trajectory(uint32_t version, uint32_t task, uint64_t learner_id) {
  const diffusion::DenoiserConfig c = diffusion::DenoiserConfig::tiny();
  wire::TrajectoryData d;
  d.run_id = "run";
  d.version = version;
  d.learner_id = learner_id;
  d.actor_id = "host:3";
  d.task_id = task;
  d.track_id = "t" + std::to_string(task);
  d.start_frame = static_cast<int32_t>(15 * task);
  d.seed = 100 + task;
  d.latents.assign(kSteps + 1, nn::Matrix<float>::Constant(c.frames, c.motion_channels, 0.5f));
  d.log_probs.assign(kSteps, -1.0);
  d.r_imit = 0.125;
  d.r_anti = 0.25;
  d.metrics = {{"pfc", 2.0}};
  return wire::make_trajectory(d);
}

TEST(EvaluationDue, EveryEvalEveryVersionsAndTheLast) {
  EvaluatorOptions o;
  o.eval_every = 5;
  o.exit_after_version = 7;
  std::vector<uint32_t> due;
  for (uint32_t v = 0; v <= 11; ++v)
    if (evaluation_due(o, v)) due.push_back(v);
  EXPECT_EQ(due, (std::vector<uint32_t>{0, 5, 7, 10}));
  o.eval_every = 0;
  EXPECT_FALSE(evaluation_due(o, 0));
  EXPECT_TRUE(evaluation_due(o, 7));
}

TEST(EvaluatorIntake, WeightsQueuedTrajectoriesShownOtherLearnersRefused) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("dancerl_intake_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    auto store = metrics_store::MetricsStore::open((dir / "m.db").string());
    ASSERT_TRUE(store.has_value()) << store.error().message;
    ArchiveWriter writer(std::move(*store), 64);
    EvaluatorOptions o;
    o.eval_every = 2;
    Intake in(o, writer);
    in.on_weights(weights(0, 11));
    in.on_weights(weights(1, 11));
    const RunState& r = in.runs.at("run");
    EXPECT_EQ(r.version, 1u);
    ASSERT_EQ(r.pending.size(), 1u);
    EXPECT_EQ(r.pending.begin()->first, 0u) << "version 0 is due, 1 is not";

    in.on_weights(weights(2, 12));  // a second learner
    EXPECT_EQ(in.report.conflicts, 1);
    EXPECT_EQ(r.version, 1u);

    in.on_trajectory(trajectory(1, 1, 11));
    ASSERT_EQ(in.batch.size(), 1u);
    const metrics_store::SampleRecord& s = in.batch[0];
    EXPECT_EQ(s.version, 1);
    EXPECT_EQ(s.task_id, 1);
    EXPECT_EQ(s.track_id, "t1");
    EXPECT_EQ(s.start_frame, 15);
    EXPECT_EQ(s.seed, 101u);
    EXPECT_EQ(s.actor_id, "host:3");
    EXPECT_EQ(s.r_imit, 0.125);
    EXPECT_EQ(s.metrics, (metrics_store::NamedValues{{"pfc", 2.0}}));

    msg::Trajectory bad = trajectory(1, 0, 11);
    bad.latents().pop_back();
    bad.checksum(wire::trajectory_checksum(bad));
    in.on_trajectory(bad);
    EXPECT_EQ(in.report.refused, 1);
    in.on_trajectory(trajectory(0, 0, 11));  // not the open version
    in.on_trajectory(trajectory(1, 0, 12));  // another learner's
    EXPECT_EQ(in.batch.size(), 1u);
    EXPECT_EQ(in.report.conflicts, 2);

    in.flush();
    EXPECT_TRUE(in.batch.empty());
    ASSERT_TRUE(writer.drain(5s, 5s));
    EXPECT_EQ(writer.counts().shown, 1);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dancerl::evaluator
