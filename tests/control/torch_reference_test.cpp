// Every gradient of core/control against the same networks and losses written in PyTorch 1.13
// (tests/control/torch_reference.py, run by Debian's /usr/bin/python3, in double), on the
// same weights and inputs, for each activation: the policy's log-probability (MLP weights and
// log_std), PPO's clipped surrogate with the entropy bonus, the clipped value loss, and the
// discriminator's least-squares loss with the gradient penalty, whose second-order term torch
// gets from torch.autograd.grad(create_graph=True). Each tensor's gradient is compared
// relative to its largest |gradient|: double within 1e-9, float within 1e-4.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tests/control/control_test_util.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl::control {
namespace {

namespace fs = std::filesystem;
using testing::Evaluation;
using testing::Problem;

constexpr double kDoubleTolerance = 1e-9;
constexpr double kFloatTolerance = 1e-4;

void write_f64(const fs::path& path, std::span<const double> values) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(values.data()),
            static_cast<std::streamsize>(values.size_bytes()));
  ASSERT_TRUE(out.good()) << path;
}

void write_f64(const fs::path& path, const Matrix<double>& m) {
  write_f64(path, std::span<const double>(m.data(), static_cast<size_t>(m.size())));
}

void write_f64(const fs::path& path, const Vector<double>& v) {
  write_f64(path, std::span<const double>(v.data(), static_cast<size_t>(v.size())));
}

std::vector<double> read_f64(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<double> values;
  double v;
  while (in.read(reinterpret_cast<char*>(&v), sizeof v)) values.push_back(v);
  return values;
}

void write_problem(const Problem& p, const fs::path& dir) {
  fs::create_directories(dir);
  {
    std::ofstream cfg(dir / "config.txt");
    cfg << "observations " << p.policy_config.observations << "\nactions "
        << p.policy_config.actions << "\nfeatures " << p.features << "\nreal " << p.real.rows()
        << "\nfake " << p.fake.rows() << "\nrows " << p.rows << "\nhidden";
    for (const Index h : p.hidden) cfg << ' ' << h;
    cfg.precision(17);
    cfg << "\nactivation " << activation_name(p.activation) << "\nclip " << p.ppo.clip
        << "\nvalue_clip " << p.ppo.value_clip << "\nvalue_coefficient " << p.ppo.value_coefficient
        << "\nentropy_coefficient " << p.ppo.entropy_coefficient << "\ngradient_penalty "
        << p.disc.gradient_penalty << '\n';
  }
  std::ofstream(dir / "policy.manifest")
      << GaussianPolicy<double>(p.policy_config).layout().manifest();
  std::ofstream(dir / "value.manifest")
      << ValueFunction<double>(p.value_config).layout().manifest();
  std::ofstream(dir / "disc.manifest") << Discriminator<double>(p.disc_config).layout().manifest();
  write_f64(dir / "policy.f64", p.policy_params);
  write_f64(dir / "value.f64", p.value_params);
  write_f64(dir / "disc.f64", p.disc_params);
  write_f64(dir / "obs.f64", p.obs);
  write_f64(dir / "actions.f64", p.actions);
  write_f64(dir / "weights.f64", p.weights);
  write_f64(dir / "old_log_prob.f64", p.old_log_prob);
  write_f64(dir / "advantages.f64", p.advantages);
  write_f64(dir / "old_values.f64", p.old_values);
  write_f64(dir / "returns.f64", p.returns);
  write_f64(dir / "real.f64", p.real);
  write_f64(dir / "fake.f64", p.fake);
}

// Each tensor of `layout` in `cpp` against torch's, relative to the tensor's largest |g|;
// returns the worst error.
template <class T>
double compare_grads(const nn::ParamLayout& layout, const nn::Buffer<T>& cpp,
                     const std::vector<double>& torch, double tolerance, const std::string& what) {
  EXPECT_EQ(torch.size(), cpp.size()) << what;
  if (torch.size() != cpp.size()) return 1.0;
  const std::vector<double> mine(cpp.begin(), cpp.end());
  double worst = 0;
  for (const nn::ParamEntry& e : layout.entries()) {
    const auto n = static_cast<size_t>(e.span.size());
    const auto at = static_cast<size_t>(e.span.offset);
    const std::span<const double> g_torch(torch.data() + at, n);
    double largest = 0;
    for (const double g : g_torch) largest = std::max(largest, std::abs(g));
    EXPECT_GT(largest, 0.0) << what << ": " << e.name << " receives no gradient in torch";
    const double err =
        nn::testing::relative_error(std::span<const double>(mine.data() + at, n), g_torch);
    EXPECT_LE(err, tolerance) << what << ": gradient of " << e.name << " (max |g| " << largest
                              << ")";
    worst = std::max(worst, err);
  }
  return worst;
}

template <class T>
void compare_case(const Problem& p, const fs::path& dir, double tolerance, const char* scalar) {
  const Evaluation<T> e = testing::evaluate<T>(p);
  const std::string what = std::string(activation_name(p.activation)) + " " + scalar;
  const std::vector<double> scalars = read_f64(dir / "scalars.f64");
  ASSERT_EQ(scalars.size(), e.scalars.size()) << what;
  for (size_t i = 0; i < scalars.size(); ++i)
    EXPECT_LE(std::abs(e.scalars[i] - scalars[i]), tolerance * std::max(1.0, std::abs(scalars[i])))
        << what << ": scalar " << i << " " << e.scalars[i] << " vs torch " << scalars[i];
  const GaussianPolicy<T> policy(p.policy_config);
  const ValueFunction<T> value(p.value_config);
  const Discriminator<T> disc(p.disc_config);
  const double logp = compare_grads(policy.layout(), e.logp_grads, read_f64(dir / "logp_grads.f64"),
                                    tolerance, what + " log-prob");
  const double ppo = compare_grads(policy.layout(), e.ppo_grads, read_f64(dir / "ppo_grads.f64"),
                                   tolerance, what + " PPO surrogate");
  const double val = compare_grads(value.layout(), e.value_grads, read_f64(dir / "value_grads.f64"),
                                   tolerance, what + " value");
  const double dsc = compare_grads(disc.layout(), e.disc_grads, read_f64(dir / "disc_grads.f64"),
                                   tolerance, what + " discriminator");
  std::printf("%s vs torch: log-prob %.1e, PPO %.1e, value %.1e, discriminator+GP %.1e\n",
              what.c_str(), logp, ppo, val, dsc);
}

TEST(TorchReference, EveryGradientMatchesPyTorch) {
  const fs::path root =
      fs::temp_directory_path() / ("dancerl_control_torch_" + std::to_string(::getpid()));
  std::vector<Problem> problems;
  std::vector<fs::path> dirs;
  std::string command =
      "/usr/bin/python3 " + std::string(DANCERL_SOURCE_DIR) + "/tests/control/torch_reference.py";
  uint64_t seed = 100;
  for (const MlpActivation a : {MlpActivation::relu, MlpActivation::elu, MlpActivation::tanh}) {
    problems.push_back(testing::make_problem(a, seed += 20));
    dirs.push_back(root / activation_name(a));
    write_problem(problems.back(), dirs.back());
    command += " " + dirs.back().string();
  }
  const dancerl::testing::CommandResult r = dancerl::testing::run_shell(command + " 2>&1");
  std::printf("%s", r.output.c_str());
  ASSERT_EQ(r.exit_code, 0) << command << " failed (Debian's python3-torch missing? "
                            << "deploy/install-deps.sh installs it):\n"
                            << r.output;
  for (size_t i = 0; i < problems.size(); ++i) {
    compare_case<double>(problems[i], dirs[i], kDoubleTolerance, "double");
    compare_case<float>(problems[i], dirs[i], kFloatTolerance, "float");
  }
  fs::remove_all(root);
}

}  // namespace
}  // namespace dancerl::control
