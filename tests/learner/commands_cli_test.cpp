// `dancerl pretrain` and `dancerl generate` run as a user would: a tiny run, its resumption,
// a generated dance, and bad input (an --out that exists, --resume without a file, a preset
// that differs from the checkpoint, a corrupted checkpoint, music shorter than one window,
// --seconds longer than the music): each a clear error and exit code 1, never a crash.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "tests/support/run_command.hpp"
#include "core/diffusion/checkpoint.hpp"
#include "core/motion/motion_file.hpp"
#include "core/music/audio.hpp"
#include "learner/rl_state.hpp"
#include "storage/corpus/manifest.hpp"
#include "tests/learner/learner_test_util.hpp"

namespace dancerl::learner {
namespace {

using testing::small_corpus;
using testing::temp_dir;
namespace fs = std::filesystem;

using dancerl::testing::CommandResult;

CommandResult run(const std::string& args) { return dancerl::testing::run_dancerl(args); }

// exit code 1 and a message holding `words`.
void expect_clear_error(const CommandResult& r, const std::string& words) {
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("error"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(words), std::string::npos) << "expected '" << words << "' in:\n"
                                                     << r.output;
}

std::string pretrain_args(const fs::path& out, int steps) {
  return "pretrain --corpus " + small_corpus() + " --out " + out.string() +
         " --preset tiny --batch 2 --threads 1 --warmup 1 --validation-windows 0 --steps " +
         std::to_string(steps);
}

// Flips one byte in the middle of a copy of `from`.
fs::path corrupted_copy(const fs::path& from, const fs::path& to) {
  fs::copy_file(from, to, fs::copy_options::overwrite_existing);
  std::fstream f(to, std::ios::in | std::ios::out | std::ios::binary);
  const auto size = static_cast<std::streamoff>(fs::file_size(to));
  f.seekg(size / 2);
  char c = 0;
  f.read(&c, 1);
  c = static_cast<char>(c ^ 0x5a);
  f.seekp(size / 2);
  f.write(&c, 1);
  return to;
}

class CommandsCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ASSERT_FALSE(small_corpus().empty());
    dir_ = temp_dir("cli");
    checkpoint_ = dir_ / "tiny.ckpt";
    const CommandResult r = run(pretrain_args(checkpoint_, 2));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("step 2"), std::string::npos) << r.output;
    const auto corpus = corpus::load_corpus(small_corpus());
    ASSERT_TRUE(corpus.has_value());
    track_ = corpus->track_path(corpus->tracks[0]);
    track_seconds_ = corpus->tracks[0].duration_s;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static inline fs::path dir_, checkpoint_;
  static inline std::string track_;
  static inline double track_seconds_ = 0;
};

TEST_F(CommandsCli, PretrainResumesAndContinuesToTheNewStepCount) {
  const fs::path out = dir_ / "resumed.ckpt";
  fs::copy_file(checkpoint_, out);
  const CommandResult r = run(pretrain_args(out, 4) + " --resume");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto ck = diffusion::load_checkpoint(out.string());
  ASSERT_TRUE(ck.has_value()) << ck.error().message;
  EXPECT_EQ(ck->state.step, 4);
}

TEST_F(CommandsCli, PretrainRefusesAnExistingOutWithoutResume) {
  const auto before = fs::last_write_time(checkpoint_);
  expect_clear_error(run(pretrain_args(checkpoint_, 2)), "--resume");
  EXPECT_EQ(fs::last_write_time(checkpoint_), before);
}

TEST_F(CommandsCli, PretrainResumeNeedsAFile) {
  expect_clear_error(run(pretrain_args(dir_ / "missing.ckpt", 2) + " --resume"),
                     "no checkpoint to resume");
}

TEST_F(CommandsCli, PretrainRefusesAPresetOtherThanTheCheckpoints) {
  const fs::path out = dir_ / "preset.ckpt";
  fs::copy_file(checkpoint_, out, fs::copy_options::overwrite_existing);
  const CommandResult r = run("pretrain --corpus " + small_corpus() + " --out " + out.string() +
                              " --preset small --steps 4 --resume");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("width 64"), std::string::npos) << r.output;   // the checkpoint's
  EXPECT_NE(r.output.find("width 128"), std::string::npos) << r.output;  // the flags'
}

TEST_F(CommandsCli, PretrainRefusesACorruptedCheckpoint) {
  const fs::path bad = corrupted_copy(checkpoint_, dir_ / "corrupt.ckpt");
  const CommandResult r = run(pretrain_args(bad, 4) + " --resume");
  expect_clear_error(r, bad.string());
  fs::resize_file(bad, 100);  // truncated
  expect_clear_error(run(pretrain_args(bad, 4) + " --resume"), bad.string());
}

TEST_F(CommandsCli, PretrainRefusesAnOutInAMissingFolderBeforeTraining) {
  expect_clear_error(run(pretrain_args(dir_ / "no_folder" / "x.ckpt", 2)), "does not exist");
}

TEST_F(CommandsCli, PretrainResumedAtOrPastStepsTrainsNothing) {
  const fs::path out = dir_ / "done.ckpt";
  fs::copy_file(checkpoint_, out, fs::copy_options::overwrite_existing);
  const auto before = fs::last_write_time(out);
  const CommandResult done = run(pretrain_args(out, 2) + " --resume");
  EXPECT_EQ(done.exit_code, 0) << done.output;
  EXPECT_NE(done.output.find("nothing to train"), std::string::npos) << done.output;
  expect_clear_error(run(pretrain_args(out, 1) + " --resume"), "past --steps 1");
  EXPECT_EQ(fs::last_write_time(out), before);
}

TEST_F(CommandsCli, PretrainRefusesAnUnknownPreset) {
  expect_clear_error(run("pretrain --corpus " + small_corpus() + " --out " +
                         (dir_ / "p.ckpt").string() + " --preset huge --steps 2"),
                     "huge");
  EXPECT_FALSE(fs::exists(dir_ / "p.ckpt"));
}

TEST_F(CommandsCli, GenerateWritesADanceOfTheRequestedLength) {
  const fs::path out = dir_ / "dance.motion";
  const CommandResult r = run("generate --ckpt " + checkpoint_.string() + " --music " + track_ +
                              " --seconds 6 --steps 4 --threads 1 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto motion = motion::read_motion(out.string());
  ASSERT_TRUE(motion.has_value()) << motion.error().message;
  EXPECT_EQ(motion->frames(), 180);
  EXPECT_TRUE(motion->root_position.allFinite());
}

TEST_F(CommandsCli, GenerateRefusesMusicShorterThanOneWindow) {
  const fs::path wav = dir_ / "short.wav";
  std::vector<float> samples(3 * 22050);
  for (size_t i = 0; i < samples.size(); ++i)
    samples[i] =
        0.3f *
        static_cast<float>(std::sin(2 * std::numbers::pi * 220.0 * static_cast<double>(i) / 22050));
  ASSERT_TRUE(music::write_wav(wav.string(), samples, 22050).has_value());
  const fs::path out = dir_ / "short.motion";
  expect_clear_error(run("generate --ckpt " + checkpoint_.string() + " --music " + wav.string() +
                         " --out " + out.string()),
                     "shorter than the model's 5");
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CommandsCli, GenerateRefusesSecondsLongerThanTheMusic) {
  const fs::path out = dir_ / "long.motion";
  const CommandResult r =
      run("generate --ckpt " + checkpoint_.string() + " --music " + track_ + " --seconds " +
          std::to_string(track_seconds_ + 10) + " --out " + out.string());
  expect_clear_error(r, "shorter than --seconds");
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CommandsCli, GenerateRefusesACorruptedCheckpoint) {
  const fs::path bad = corrupted_copy(checkpoint_, dir_ / "corrupt_generate.ckpt");
  const fs::path out = dir_ / "corrupt.motion";
  expect_clear_error(run("generate --ckpt " + bad.string() + " --music " + track_ +
                         " --seconds 5 --out " + out.string()),
                     bad.string());
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CommandsCli, GenerateRefusesANonCheckpointAndBadFlags) {
  const fs::path out = dir_ / "bad.motion";
  // A WAV given as the checkpoint.
  expect_clear_error(run("generate --ckpt " + track_ + " --music " + track_ +
                         " --seconds 5 --out " + out.string()),
                     track_);
  const CommandResult r = run("generate --ckpt " + checkpoint_.string() + " --music " + track_ +
                              " --seconds 5 --steps 0 --out " + out.string());
  expect_clear_error(r, "--steps");
  // More DDIM steps than the schedule has (T = 1000) aborted on an internal check before.
  const CommandResult many = run("generate --ckpt " + checkpoint_.string() + " --music " + track_ +
                                 " --seconds 5 --steps 1000 --out " + out.string());
  expect_clear_error(many, "DDIM steps must be 1 to 999");
  EXPECT_FALSE(fs::exists(out));
}

// A thread count the system cannot start aborted with an uncaught std::system_error.
TEST_F(CommandsCli, ThreadCountsAreCheckedByEveryCommand) {
  const fs::path out = dir_ / "threads.motion";
  for (const std::string& args :
       {"generate --ckpt " + checkpoint_.string() + " --music " + track_ + " --seconds 5 --out " +
            out.string() + " --threads 100000",
        "pretrain --corpus " + small_corpus() + " --out " + (dir_ / "t.ckpt").string() + " --threads 0",
        std::string("actor --run r --threads 1000"), std::string("learner --run r --threads -1"),
        std::string("evaluator --run r --db x.db --threads 300"),
        std::string("launch local --actor-threads 999"), std::string("launch local --learner-threads 0")}) {
    const CommandResult r = run(args);
    EXPECT_NE(r.exit_code, 0) << args << ": " << r.output;
    EXPECT_NE(r.output.find("must be in [1, 256], got"), std::string::npos) << args << ": " << r.output;
  }
  EXPECT_FALSE(fs::exists(out));
}

// --skip-final-steps must leave a step of the gradient; launch says so before it starts any role.
TEST_F(CommandsCli, LaunchRefusesSkippingEveryStepBeforeStartingAnything) {
  const CommandResult r = run("launch local --ddim-steps 20 --skip-final-steps 20 --run skip-all --db " +
                              (dir_ / "skip.db").string());
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("--skip-final-steps must lie in 0 .. --ddim-steps - 1 (19), got 20"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "skip.db"));
}

}  // namespace
}  // namespace dancerl::learner

namespace dancerl::learner {
namespace {

// `dancerl model export`: the weights-only form samples exactly what the checkpoint
// sampled (same dance bit for bit), is smaller, and `model info` tells the two apart;
// `generate` also takes a learner state; export refuses to overwrite without --force.
TEST_F(CommandsCli, ModelExportKeepsTheSamplingWeights) {
  const fs::path exported = dir_ / "weights.ckpt";
  const CommandResult r = run("model export " + checkpoint_.string() + " --out " + exported.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_LT(fs::file_size(exported), fs::file_size(checkpoint_) / 2);
  const CommandResult info = run("model info " + exported.string());
  ASSERT_EQ(info.exit_code, 0) << info.output;
  EXPECT_NE(info.output.find("none (weights only)"), std::string::npos) << info.output;
  EXPECT_NE(run("model info " + checkpoint_.string()).output.find("Adam moments"), std::string::npos);
  expect_clear_error(run("model export " + checkpoint_.string() + " --out " + exported.string()), "--force");
  expect_clear_error(run("model info " + track_), track_);

  const std::string dance = " --music " + track_ + " --seconds 5 --steps 3 --threads 1 --seed 4 --out ";
  ASSERT_EQ(run("generate --ckpt " + checkpoint_.string() + dance + (dir_ / "a.motion").string()).exit_code, 0);
  ASSERT_EQ(run("generate --ckpt " + exported.string() + dance + (dir_ / "b.motion").string()).exit_code, 0);
  const auto a = motion::read_motion((dir_ / "a.motion").string());
  const auto b = motion::read_motion((dir_ / "b.motion").string());
  ASSERT_TRUE(a.has_value() && b.has_value());
  EXPECT_EQ(a->root_position, b->root_position);
  EXPECT_EQ(a->local_rotation, b->local_rotation);

  // A learner state holding the same weights.
  RlState state;
  state.run_id = "cli";
  auto ck = diffusion::load_checkpoint(checkpoint_.string());
  ASSERT_TRUE(ck.has_value());
  state.model = std::move(*ck);
  const fs::path state_file = dir_ / "learner.state";
  ASSERT_TRUE(save_rl_state(state_file.string(), state).has_value());
  ASSERT_EQ(run("generate --ckpt " + state_file.string() + dance + (dir_ / "c.motion").string()).exit_code, 0);
  const auto c = motion::read_motion((dir_ / "c.motion").string());
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(a->local_rotation, c->local_rotation);
}

}  // namespace
}  // namespace dancerl::learner
