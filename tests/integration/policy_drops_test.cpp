// A real policy learner process, and this test as its only actor over real DDS: it collects
// the two rollouts of version 0 with the published policy (as `actor --job policy` does) and
// sends bad ones around them — another run, another learner, another version, an unknown
// task, a wrong seed, NaN, a wrong shape, a bad checksum, a duplicate. Each is dropped and
// counted by kind in the iteration record, and none enters the update: the policy the
// learner ends with is the serial trainer's, bit for bit.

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

#include "core/physics/tracking_env.hpp"
#include "core/policy/rollout.hpp"
#include "idl/bus/bus.hpp"
#include "idl/policyPubSubTypes.h"
#include "idl/rlPubSubTypes.h"
#include "idl/wire/policy_wire.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/text_file.hpp"

extern char** environ;

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using testing::read_text;
using testing::run_dancerl;

const std::string kSettings =
    " --iterations 1 --rollouts 2 --steps 64 --episode-steps 32 --tiny --seed 3";

pid_t spawn_dancerl(const std::string& args, const fs::path& log) {
  const auto r = testing::run_shell("'" + testing::dancerl_exe() + "' " + args + " > '" +
                                    log.string() + "' 2>&1 & echo $!");
  return std::stoi(r.output);
}

template <class T, class Reader>
std::optional<T> take_one(Reader& reader, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    reader.wait(std::chrono::milliseconds(100));
    std::vector<T> got;
    reader.take(got);
    if (!got.empty()) return got.back();
  }
  return std::nullopt;
}

// The rollouts of `work` collected as an actor does: the environment of the policy's layout
// on the catalog's skeleton.
std::vector<policy::Rollout> collect(const policy::ReferenceSet& refs,
                                     const wire::PolicyWork& work) {
  auto config = physics::env_config_from_layout(work.model.observation_layout);
  EXPECT_TRUE(config.has_value());
  auto humanoid = physics::make_env_humanoid(motion::make_skeleton(refs.height_m), *config);
  auto env = physics::TrackingEnv::create(*humanoid, *config);
  auto prepared = policy::prepare_references(**humanoid, refs);
  const policy::ActingPolicy acting(work.model);
  std::vector<policy::Rollout> out;
  for (const msg::RolloutTask& t : work.tasks) {
    auto r = policy::collect_rollout(*env, acting, *prepared, work.rollout, t.seed());
    EXPECT_TRUE(r.has_value()) << r.error().message;
    r->version = work.version;
    r->task_id = t.id();
    out.push_back(std::move(*r));
  }
  return out;
}

TEST(PolicyDrops, BadRolloutsAreCountedAndNeverEnterTheUpdate) {
  const fs::path dir =
      fs::temp_directory_path() / ("dancerl_policy_drops_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string corpus = (dir / "corpus").string();
  ASSERT_EQ(run_dancerl("corpus make --out " + corpus + " --tracks 10 --dancers 2").exit_code, 0);
  const auto serial = run_dancerl("policy train --corpus " + corpus + " --out " +
                                  (dir / "serial").string() + kSettings + " --eval-every 0");
  ASSERT_EQ(serial.exit_code, 0) << serial.output;

  const int domain = 120 + (getpid() + 70) % 80;
  auto participant = bus::Participant::create({.domain = domain, .name = "policy drops test"});
  ASSERT_TRUE(participant.has_value()) << participant.error().message;
  auto motions = bus::Reader<msg::MotionCatalogPubSubType>::create(
      *participant, wire::kMotionsTopic, "catalog_reader");
  auto weights = bus::Reader<msg::PolicyWeightsPubSubType>::create(
      *participant, wire::kPolicyWeightsTopic, "weights_reader");
  auto iterations = bus::Reader<msg::IterationPubSubType>::create(
      *participant, wire::kIterationsTopic, "iteration_reader");
  auto rollouts = bus::Writer<msg::RolloutPubSubType>::create(*participant, wire::kRolloutsTopic,
                                                              "trajectory_writer");
  ASSERT_TRUE(motions && weights && iterations && rollouts);
  const pid_t learner = spawn_dancerl("policy-learner --run drops --corpus " + corpus +
                                          " --state " + (dir / "l.state").string() + kSettings +
                                          " --domain " + std::to_string(domain),
                                      dir / "learner.log");
  ASSERT_GT(learner, 0);

  const auto catalog = take_one<msg::MotionCatalog>(**motions, 60);
  ASSERT_TRUE(catalog.has_value()) << read_text(dir / "learner.log");
  const auto w0 = take_one<msg::PolicyWeights>(**weights, 60);
  ASSERT_TRUE(w0.has_value()) << read_text(dir / "learner.log");
  auto refs = wire::read_motion_catalog(*catalog);
  auto work = wire::read_policy_weights(*w0);
  ASSERT_TRUE(refs && work);
  ASSERT_EQ(work->tasks.size(), 2u);
  const std::vector<policy::Rollout> good = collect(*refs, *work);
  ASSERT_EQ(good.size(), 2u);
  // The learner's rollout reader must be matched before anything is sent (volatile writer).
  for (int i = 0; i < 300 && (*rollouts)->matched() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_GT((*rollouts)->matched(), 0);
  const std::string run = "drops", lid = work->learner_id, actor = "test:1";
  auto send = [&](const msg::Rollout& m) { ASSERT_TRUE((*rollouts)->write(m).has_value()); };
  auto resealed = [](msg::Rollout m) {
    m.checksum(wire::rollout_checksum(m));
    return m;
  };

  send(wire::make_rollout("other", lid, actor, good[0]));        // run
  send(wire::make_rollout(run, "another:2@3", actor, good[0]));  // learner
  policy::Rollout later = good[0];
  later.version = 7;
  send(wire::make_rollout(run, lid, actor, later));  // stale
  policy::Rollout unknown = good[0];
  unknown.task_id = 9;
  send(wire::make_rollout(run, lid, actor, unknown));  // task
  msg::Rollout seed = wire::make_rollout(run, lid, actor, good[0]);
  seed.seed(seed.seed() + 1);
  send(resealed(seed));  // seed
  msg::Rollout nan = wire::make_rollout(run, lid, actor, good[0]);
  nan.rewards()[5] = std::nanf("");
  send(resealed(nan));  // nan
  msg::Rollout shape = wire::make_rollout(run, lid, actor, good[0]);
  shape.observations().pop_back();
  send(resealed(shape));  // shape
  msg::Rollout tampered = wire::make_rollout(run, lid, actor, good[0]);
  tampered.actions()[3] += 0.25f;
  send(tampered);  // checksum
  send(wire::make_rollout(run, lid, actor, good[0]));
  send(wire::make_rollout(run, lid, "test:2", good[0]));  // duplicate
  send(wire::make_rollout(run, lid, actor, good[1]));

  const auto it = take_one<msg::Iteration>(**iterations, 120);
  ASSERT_TRUE(it.has_value()) << read_text(dir / "learner.log");
  int status = 0;
  for (int i = 0; i < 300 && waitpid(learner, &status, WNOHANG) != learner; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  kill(learner, SIGKILL);  // no-op when it has exited
  EXPECT_EQ(it->version(), 0u);
  EXPECT_EQ(it->samples(), 2u);
  std::map<std::string, uint64_t> dropped;
  for (const msg::Count& c : it->dropped()) dropped[c.name()] = c.value();
  const std::map<std::string, uint64_t> expected = {
      {"run", 1}, {"learner", 1}, {"stale", 1},    {"task", 1},     {"seed", 1},
      {"nan", 1}, {"shape", 1},   {"checksum", 1}, {"duplicate", 1}};
  EXPECT_EQ(dropped, expected) << read_text(dir / "learner.log");
  ASSERT_EQ(it->accepted().size(), 2u);
  for (const msg::AcceptedSample& a : it->accepted()) EXPECT_EQ(a.actor_id(), actor);
  EXPECT_EQ(read_text(dir / "policy.model"), read_text(dir / "serial/policy.model"));
  EXPECT_FALSE(read_text(dir / "policy.model").empty());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dancerl
