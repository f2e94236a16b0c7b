// A real learner process, and this test as its only actor over real DDS: bad trajectories
// (NaN, wrong run, wrong shape, unknown music, bad checksum, a duplicate, an older version)
// are dropped and counted by kind, and never enter a gradient: every iteration is made of
// exactly the valid samples of its own version.

#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <thread>

#include "idl/bus/bus.hpp"
#include "idl/rlPubSubTypes.h"
#include "idl/wire/wire.hpp"
#include "tests/support/run_command.hpp"

extern char** environ;

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using testing::run_dancerl;

constexpr int kSteps = 4;

msg::Trajectory valid(const msg::Weights& w, const msg::Task& task) {
  msg::Trajectory t;
  t.run_id(w.run_id());
  t.version(w.version());
  t.actor_id("test:1");
  t.task_id(task.id());
  t.track_id(task.track_id());
  t.start_frame(task.start_frame());
  t.seed(task.seed());
  t.steps(kSteps);
  t.frames(static_cast<int32_t>(w.frames()));
  t.channels(static_cast<int32_t>(w.motion_channels()));
  std::vector<float> latents(static_cast<size_t>((kSteps + 1) * w.frames() * w.motion_channels()));
  for (size_t i = 0; i < latents.size(); ++i) latents[i] = 0.5f * std::sin(0.01f * static_cast<float>(i) + task.id());
  t.latents(std::move(latents));
  t.log_probs(std::vector<double>(kSteps, -1.0));
  t.r_imit(0.1 * task.id());
  t.r_anti(0.05 * task.id());
  t.r_policy(0.1);
  t.checksum(wire::trajectory_checksum(t));
  t.learner_id(w.learner_id());
  return t;
}

TEST(LearnerDrops, BadAndOlderTrajectoriesNeverEnterAnUpdate) {
  const fs::path dir = fs::temp_directory_path() / ("dancerl_drops_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  ASSERT_EQ(run_dancerl("corpus make --out " + (dir / "corpus").string() + " --tracks 5 --dancers 1").exit_code, 0);
  const auto base = run_dancerl("pretrain --corpus " + (dir / "corpus").string() + " --out " + (dir / "tiny.ckpt").string() +
                                " --preset tiny --steps 2 --warmup 1 --validation-windows 0 --threads 1");
  ASSERT_EQ(base.exit_code, 0) << base.output;

  const int domain = 60 + static_cast<int>(getpid() % 40);
  const std::string exe = testing::dancerl_exe();
  std::vector<std::string> args = {exe, "learner", "--base", (dir / "tiny.ckpt").string(), "--run", "drops",
                                   "--corpus", (dir / "corpus").string(), "--state", (dir / "l.state").string(),
                                   "--samples-per-iter", "4", "--samples-per-track", "2", "--ddim-steps",
                                   std::to_string(kSteps), "--iterations", "2", "--threads", "1", "--domain",
                                   std::to_string(domain)};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t learner = -1;
  ASSERT_EQ(posix_spawn(&learner, exe.c_str(), nullptr, nullptr, argv.data(), environ), 0);

  auto participant = bus::Participant::create({.domain = domain});
  ASSERT_TRUE(participant.has_value());
  auto weights = bus::Reader<msg::WeightsPubSubType>::create(*participant, wire::kWeightsTopic, "weights_reader");
  auto iterations = bus::Reader<msg::IterationPubSubType>::create(*participant, wire::kIterationsTopic, "iteration_reader");
  auto out = bus::Writer<msg::TrajectoryPubSubType>::create(*participant, wire::kTrajectoriesTopic, "trajectory_writer");
  ASSERT_TRUE(weights.has_value() && iterations.has_value() && out.has_value());

  auto next_weights = [&](uint32_t version) -> std::optional<msg::Weights> {
    for (int i = 0; i < 600; ++i) {
      (*weights)->wait(std::chrono::milliseconds(100));
      std::vector<msg::Weights> got;
      (*weights)->take(got);
      for (msg::Weights& w : got)
        if (w.version() == version) return w;
    }
    return std::nullopt;
  };
  auto wait_matched = [&] {
    for (int i = 0; i < 100 && (*out)->matched() < 1; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  };

  const auto w0 = next_weights(0);
  ASSERT_TRUE(w0.has_value()) << "no weights v0 from the learner";
  ASSERT_EQ(w0->tasks().size(), 4u);
  wait_matched();
  // The bad ones first.
  {
    msg::Trajectory nan = valid(*w0, w0->tasks()[0]);
    nan.latents()[7] = std::nanf("");
    nan.checksum(wire::trajectory_checksum(nan));
    msg::Trajectory wrong_run = valid(*w0, w0->tasks()[1]);
    wrong_run.run_id("another");
    wrong_run.checksum(wire::trajectory_checksum(wrong_run));
    msg::Trajectory shape = valid(*w0, w0->tasks()[2]);
    shape.latents().resize(shape.latents().size() - 151);
    shape.checksum(wire::trajectory_checksum(shape));
    msg::Trajectory music = valid(*w0, w0->tasks()[3]);
    music.track_id("no_such_track");
    music.checksum(wire::trajectory_checksum(music));
    msg::Trajectory corrupt = valid(*w0, w0->tasks()[0]);
    corrupt.latents()[3] += 1.0f;  // after the checksum was taken
    for (const msg::Trajectory* t : {&nan, &wrong_run, &shape, &music, &corrupt}) ASSERT_TRUE((*out)->write(*t).has_value());
  }
  // The valid ones, with a duplicate before the last (after it, the learner would already
  // be collecting the next version and count it as stale).
  for (int i = 0; i < 3; ++i) ASSERT_TRUE((*out)->write(valid(*w0, w0->tasks()[i])).has_value());
  ASSERT_TRUE((*out)->write(valid(*w0, w0->tasks()[1])).has_value());
  ASSERT_TRUE((*out)->write(valid(*w0, w0->tasks()[3])).has_value());

  const auto w1 = next_weights(1);
  ASSERT_TRUE(w1.has_value()) << "no weights v1 from the learner";
  ASSERT_TRUE((*out)->write(valid(*w0, w0->tasks()[2])).has_value());  // an older version
  for (const msg::Task& task : w1->tasks()) ASSERT_TRUE((*out)->write(valid(*w1, task)).has_value());
  ASSERT_TRUE(next_weights(2).has_value()) << "no weights v2 from the learner";

  std::map<uint32_t, msg::Iteration> its;
  for (int i = 0; i < 100 && its.size() < 2; ++i) {
    (*iterations)->wait(std::chrono::milliseconds(100));
    std::vector<msg::Iteration> got;
    (*iterations)->take(got);
    for (msg::Iteration& it : got) its[it.version()] = it;
  }
  int status = 0;
  waitpid(learner, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  ASSERT_EQ(its.size(), 2u);
  auto counts = [](const msg::Iteration& it) {
    std::map<std::string, uint64_t> m;
    for (const msg::Count& c : it.dropped()) m[c.name()] = c.value();
    return m;
  };
  const std::map<std::string, uint64_t> expected0 = {{"nan", 1}, {"wrong_run", 1}, {"shape", 1},
                                                     {"unknown_music", 1}, {"checksum", 1}, {"duplicate", 1}};
  EXPECT_EQ(counts(its[0]), expected0);
  EXPECT_EQ(its[0].samples(), 4u);
  EXPECT_FALSE(its[0].skipped());
  const std::map<std::string, uint64_t> expected1 = {{"stale", 1}};
  EXPECT_EQ(counts(its[1]), expected1);
  EXPECT_EQ(its[1].samples(), 4u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dancerl
