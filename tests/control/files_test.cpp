// The policy model and the training state on disk: bit-exact round trips, a resumed update
// equal to an uninterrupted one, and truncated, corrupted, mismatched or missing files
// refused with a message naming the file.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include "core/common/binary_io.hpp"
#include "core/common/checksum.hpp"
#include "core/control/ppo.hpp"
#include "core/control/training_state.hpp"
#include "tests/nn/gradient_check.hpp"

namespace dancerl::control {
namespace {

namespace fs = std::filesystem;
using nn::testing::random_matrix;

class Files : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("dancerl_control_files_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

PolicyConfig small_policy() {
  return PolicyConfig{.observations = 6,
                      .actions = 3,
                      .hidden = {16, 8},
                      .activation = MlpActivation::elu,
                      .log_std_init = -2.9,
                      .learn_log_std = false};
}

TrainingState make_state() {
  TrainingState s;
  s.policy_config = small_policy();
  s.value_config = MlpConfig{.in = 6, .out = 1, .hidden = {16, 8}};
  s.discriminator_config = MlpConfig{.in = 10, .out = 1, .hidden = {12}};
  const GaussianPolicy<float> policy(s.policy_config);
  const ValueFunction<float> value(s.value_config);
  const Discriminator<float> disc(*s.discriminator_config);
  s.policy = {policy.initial_params(1), nn::AdamState<float>::zeros(policy.layout().size())};
  s.value = {value.initial_params(2), nn::AdamState<float>::zeros(value.layout().size())};
  s.discriminator = {disc.initial_params(3), nn::AdamState<float>::zeros(disc.layout().size())};
  s.obs_normalizer = RunningNormalizer(6);
  s.obs_normalizer.update(random_matrix(40, 6, 4).cast<float>().eval());
  s.disc_normalizer = RunningNormalizer(10);
  s.disc_normalizer.update(random_matrix(30, 10, 5).cast<float>().eval());
  s.observation_layout = "heading-frame bodies 24, joints 69, next reference 1";
  s.observation_layout_hash = 0x1234abcd5678ef01ULL;
  s.rng = Rng{99, 0};
  s.extra = {std::byte{1}, std::byte{2}, std::byte{3}};
  return s;
}

// One learner iteration on a fixed synthetic batch: a PPO update and a discriminator step
// seeded from the state's stream, the iteration counter advanced.
void iterate(TrainingState& s) {
  const GaussianPolicy<float> policy(s.policy_config);
  const ValueFunction<float> value(s.value_config);
  const Discriminator<float> disc(*s.discriminator_config);
  PpoBatch<float> batch;
  batch.obs = random_matrix(64, 6, 10).cast<float>();
  typename GaussianPolicy<float>::Workspace ws;
  batch.actions = policy.sample(s.policy.params, batch.obs, s.rng, ws);
  batch.old_log_prob = policy.log_prob(s.policy.params, batch.obs, batch.actions, ws);
  batch.old_values = Vector<float>::Zero(64);
  batch.advantages = random_matrix(64, 1, 11).cast<float>();
  batch.returns = random_matrix(64, 1, 12).cast<float>();
  PpoConfig config;
  config.minibatch_size = 16;
  config.policy_adam.learning_rate = 1e-3;
  ppo_update(config, policy, value, std::span<float>(s.policy.params),
             std::span<float>(s.value.params), s.policy.adam, s.value.adam, batch,
             s.rng.next_bits());
  const Matrix<float> real = random_matrix(16, 10, 13).cast<float>();
  const Matrix<float> fake = random_matrix(16, 10, 14, 2.0).cast<float>();
  discriminator_update(DiscriminatorConfig{}, disc, std::span<float>(s.discriminator.params),
                       s.discriminator.adam, real, fake);
  s.iteration += 1;
}

TEST_F(Files, PolicyModelRoundTripsBitExact) {
  TrainingState s = make_state();
  iterate(s);
  const PolicyModel model = s.policy_model();
  ASSERT_TRUE(save_policy_model(path("policy.bin"), model));
  auto back = load_policy_model(path("policy.bin"));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->config, model.config);
  EXPECT_EQ(back->params, model.params);
  EXPECT_TRUE(back->obs_normalizer == model.obs_normalizer);
  EXPECT_TRUE(back->obs_normalizer.frozen());
  EXPECT_EQ(back->observation_layout, model.observation_layout);
  EXPECT_EQ(back->observation_layout_hash, model.observation_layout_hash);
  EXPECT_EQ(policy_model_to_bytes(*back), policy_model_to_bytes(model));
  // The loaded model acts as the trained one: normalized observations, the mean action.
  const GaussianPolicy<float> policy(back->config);
  const Matrix<float> raw = random_matrix(3, 6, 21, 3.0).cast<float>();
  typename GaussianPolicy<float>::Workspace ws;
  Matrix<float> normalized;
  const Matrix<float> action = mean_action(*back, policy, raw, ws, normalized);
  const Matrix<float> by_hand = s.obs_normalizer.normalize(raw);
  EXPECT_EQ(normalized, by_hand);
  EXPECT_EQ(action, policy.mean(s.policy.params, by_hand, ws));
  EXPECT_EQ(action.cols(), 3);
  EXPECT_TRUE(check_observation_layout(*back, model.observation_layout,
                                       model.observation_layout_hash, path("policy.bin")));
  const Status other = check_observation_layout(*back, "another body", 7, path("policy.bin"));
  ASSERT_FALSE(other);
  EXPECT_NE(other.error().message.find(path("policy.bin")), std::string::npos);
  EXPECT_NE(other.error().message.find("another body"), std::string::npos);
}

TEST_F(Files, TrainingStateRoundTripsAndResumesBitForBit) {
  TrainingState straight = make_state();
  iterate(straight);
  ASSERT_TRUE(save_training_state(path("state.bin"), straight));
  iterate(straight);

  auto resumed = load_training_state(path("state.bin"));
  ASSERT_TRUE(resumed) << resumed.error().message;
  EXPECT_EQ(resumed->iteration, 1);
  EXPECT_GT(resumed->policy.adam.step, 0);
  EXPECT_EQ(training_state_to_bytes(*resumed), *read_file_bytes(path("state.bin")));
  iterate(*resumed);
  EXPECT_TRUE(*resumed == straight);  // parameters, moments, normalizers, stream: all equal
  EXPECT_EQ(training_state_to_bytes(*resumed), training_state_to_bytes(straight));

  TrainingState ppo_only = make_state();
  ppo_only.discriminator_config.reset();
  ppo_only.discriminator = {};
  ppo_only.disc_normalizer = {};
  auto bytes = training_state_from_bytes(training_state_to_bytes(ppo_only), "ppo_only");
  ASSERT_TRUE(bytes) << bytes.error().message;
  EXPECT_TRUE(*bytes == ppo_only);
}

// Every truncation (each length short of the whole file, in steps) and a flipped bit in each
// part of the file, parsed as the file's bytes; one truncated and one corrupt file on disk,
// a file of the other kind and a missing file: all refused, naming the file.
template <class Parse, class Load>
void expect_refused(const std::string& file, const std::vector<std::byte>& good, Parse parse,
                    Load load) {
  auto refused = [&](const auto& r, const std::string& what) {
    ASSERT_FALSE(r) << what;
    EXPECT_NE(r.error().message.find(file), std::string::npos) << r.error().message;
  };
  for (size_t n = 0; n < good.size(); n += 1 + good.size() / 97)
    refused(parse(std::span<const std::byte>(good.data(), n), file),
            "truncated to " + std::to_string(n));
  for (size_t at = 0; at < good.size(); at += 1 + good.size() / 61) {
    std::vector<std::byte> bad = good;
    bad[at] ^= std::byte{0x10};
    refused(parse(bad, file), "bit flipped at " + std::to_string(at));
  }
  ASSERT_TRUE(write_file_atomic(file, std::span<const std::byte>(good.data(), good.size() - 9)));
  refused(load(file), "truncated file");
  std::vector<std::byte> bad = good;
  bad[good.size() / 2] ^= std::byte{0x01};
  ASSERT_TRUE(write_file_atomic(file, bad));
  refused(load(file), "corrupt file");
  refused(load(file + ".missing"), "missing file");
}

TEST_F(Files, TruncatedCorruptAndForeignFilesAreRefused) {
  const TrainingState s = make_state();
  const std::vector<std::byte> model = policy_model_to_bytes(s.policy_model());
  const std::vector<std::byte> state = training_state_to_bytes(s);
  expect_refused(path("policy.bin"), model, policy_model_from_bytes, load_policy_model);
  expect_refused(path("state.bin"), state, training_state_from_bytes, load_training_state);
  // Fields are checked behind the checksum too: a policy of 7 observations (re-sealed with a
  // valid CRC) no longer fits its parameter layout.
  std::vector<std::byte> edited = model;
  const int64_t observations = 7;
  std::memcpy(edited.data() + 12, &observations, sizeof observations);
  const uint32_t crc = crc32(std::span<const std::byte>(edited.data(), edited.size() - 4));
  std::memcpy(edited.data() + edited.size() - 4, &crc, sizeof crc);
  auto mismatched = policy_model_from_bytes(edited, "edited.policy");
  ASSERT_FALSE(mismatched);
  EXPECT_NE(mismatched.error().message.find("edited.policy: the parameter layout"),
            std::string::npos)
      << mismatched.error().message;
  ASSERT_TRUE(write_file_atomic(path("swap.bin"), state));
  auto wrong = load_policy_model(path("swap.bin"));
  ASSERT_FALSE(wrong);
  EXPECT_NE(wrong.error().message.find("bad magic"), std::string::npos) << wrong.error().message;
}

}  // namespace
}  // namespace dancerl::control
