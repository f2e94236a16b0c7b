// The whole denoiser — its output and the gradient of
// every parameter for L = sum(x0_hat o W) — against the same architecture written in
// PyTorch 1.13 (tests/diffusion/torch_reference.py, run by Debian's /usr/bin/python3, in
// double), on the same weights and inputs. Dropout is off; one sequence has its music
// dropped, so the null embeddings and both branches of the music condition are reached.
// The C++ double model must agree to rounding (1e-10), the float model to 1e-4 (the
// bound the test holds).

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/diffusion/denoiser.hpp"
#include "tests/diffusion/diffusion_test_util.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl::diffusion {
namespace {

namespace fs = std::filesystem;
using nn::Buffer;
using testing::jittered_params;
using testing::Md;
using testing::Mf;
using testing::random_matrix;

constexpr const char* kPython = "/usr/bin/python3";

struct Case {
  DenoiserConfig config;
  std::vector<int> timesteps;
  std::vector<uint8_t> keep;
  Md x_t, music, weights;  // (S*F x 151), (S*F x 35), (S*F x 151)
  Buffer<double> params;
};

Case make_case(const DenoiserConfig& config, const nn::ParamLayout& layout, uint64_t seed) {
  Case c;
  c.config = config;
  c.timesteps = {17, 512, 999};
  c.keep = {1, 0, 1};
  const Index rows = static_cast<Index>(c.timesteps.size()) * config.frames;
  c.x_t = random_matrix(rows, config.motion_channels, seed);
  c.music = random_matrix(rows, config.music_channels, seed + 1);
  c.weights = random_matrix(rows, config.motion_channels, seed + 2);
  c.params = jittered_params<double>(layout, seed + 3);
  return c;
}

void write_doubles(const fs::path& path, const double* data, Index n) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(n * sizeof(double)));
  ASSERT_TRUE(out.good()) << path;
}

std::vector<double> read_doubles(const fs::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return {};
  std::vector<double> v(static_cast<size_t>(in.tellg()) / sizeof(double));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(v.data()),
          static_cast<std::streamsize>(v.size() * sizeof(double)));
  return v;
}

struct TorchResult {
  std::vector<double> x0_hat, grads;  // (S*F*151), (layout size)
};

void write_case(const Case& c, const nn::ParamLayout& layout, const fs::path& dir) {
  fs::create_directories(dir);
  {
    const DenoiserConfig& k = c.config;
    std::ofstream cfg(dir / "config.txt");
    cfg << "frames " << k.frames << "\nmotion_channels " << k.motion_channels << "\nmusic_channels "
        << k.music_channels << "\nwidth " << k.width << "\nlayers " << k.layers << "\nheads "
        << k.heads << "\nfeedforward " << k.feedforward << "\nmusic_encoder_layers "
        << k.music_encoder_layers << "\ntime_hidden_multiplier " << k.time_hidden_multiplier
        << "\nsequences " << c.timesteps.size() << "\ntimesteps";
    for (int t : c.timesteps) cfg << ' ' << t;
    cfg << "\nkeep";
    for (uint8_t k8 : c.keep) cfg << ' ' << int(k8);
    cfg << '\n';
    std::ofstream(dir / "manifest.txt") << layout.manifest();
  }
  write_doubles(dir / "params.f64", c.params.data(), static_cast<Index>(c.params.size()));
  write_doubles(dir / "x_t.f64", c.x_t.data(), c.x_t.size());
  write_doubles(dir / "music.f64", c.music.data(), c.music.size());
  write_doubles(dir / "weights.f64", c.weights.data(), c.weights.size());
}

// Runs the Python reference on the case folders (one process: torch's import is the slow
// part); false, with a test failure naming why, when it fails.
bool run_torch(const std::vector<fs::path>& dirs) {
  const std::string script =
      std::string(DANCERL_SOURCE_DIR) + "/tests/diffusion/torch_reference.py";
  std::string command = std::string(kPython) + " " + script;
  for (const fs::path& dir : dirs) command += " " + dir.string();
  command += " 2>&1";
  const dancerl::testing::CommandResult r = dancerl::testing::run_shell(command);
  const bool ok = r.exit_code == 0;  // also false when popen itself failed
  EXPECT_TRUE(ok) << command << " failed (Debian's python3-torch missing? "
                  << "deploy/install-deps.sh installs it):\n"
                  << r.output;
  std::printf("%s", r.output.c_str());
  return ok;
}

TorchResult read_torch(const Case& c, const nn::ParamLayout& layout, const fs::path& dir) {
  TorchResult r{read_doubles(dir / "x0_hat.f64"), read_doubles(dir / "grads.f64")};
  EXPECT_EQ(static_cast<Index>(r.x0_hat.size()), c.x_t.size());
  EXPECT_EQ(static_cast<Index>(r.grads.size()), layout.size());
  return r;
}

// The C++ model in scalar T on the case: x0_hat and the parameter gradient, in double.
template <class T>
std::pair<Md, Buffer<double>> run_cpp(const Denoiser<T>& model, const Case& c) {
  using M = nn::Matrix<T>;
  const Buffer<T> params(c.params.begin(), c.params.end());
  const M x_t = c.x_t.cast<T>(), music = c.music.cast<T>(), weights = c.weights.cast<T>();
  typename Denoiser<T>::Workspace ws;
  const M& x0_hat = model.forward(params, x_t, c.timesteps, music, c.keep, nn::Pass{}, ws);
  Md out = x0_hat.template cast<double>();
  Buffer<T> grads = model.layout().template zeros<T>();
  model.backward(params, weights, ws, grads);
  return {out, Buffer<double>(grads.begin(), grads.end())};
}

// max |a - b| / max |b| over elements [offset, offset + n).
double relative(const double* a, const double* b, Index n) {
  double diff = 0, scale = 0;
  for (Index i = 0; i < n; ++i) {
    diff = std::max(diff, std::abs(a[i] - b[i]));
    scale = std::max(scale, std::abs(b[i]));
  }
  return scale > 0 ? diff / scale : diff;
}

struct Worst {
  double output = 0;
  double gradient = 0;
  std::string tensor;
};

// Compares a C++ result with torch's: the output as a whole and every tensor's gradient
// (relative to that tensor's largest |gradient|), each within `tolerance`.
Worst compare(const nn::ParamLayout& layout, const std::pair<Md, Buffer<double>>& cpp,
              const TorchResult& torch, double tolerance, const char* what) {
  Worst worst;
  if (torch.x0_hat.size() != static_cast<size_t>(cpp.first.size()) ||
      torch.grads.size() != cpp.second.size())
    return worst;
  worst.output = relative(cpp.first.data(), torch.x0_hat.data(), cpp.first.size());
  EXPECT_LE(worst.output, tolerance) << what << ": x0_hat";
  for (const nn::ParamEntry& e : layout.entries()) {
    const double* g_torch = torch.grads.data() + e.span.offset;
    double largest = 0;
    for (Index i = 0; i < e.span.size(); ++i) largest = std::max(largest, std::abs(g_torch[i]));
    EXPECT_GT(largest, 0.0) << what << ": " << e.name << " receives no gradient in torch";
    const double err = relative(cpp.second.data() + e.span.offset, g_torch, e.span.size());
    EXPECT_LE(err, tolerance) << what << ": gradient of " << e.name << " (max |g| " << largest
                              << ")";
    if (err >= worst.gradient) {
      worst.gradient = err;
      worst.tensor = e.name;
    }
  }
  std::printf(
      "%s vs torch (double): x0_hat %.2e, worst parameter gradient %.2e (%s), %zu tensors\n", what,
      worst.output, worst.gradient, worst.tensor.c_str(), layout.entries().size());
  return worst;
}

DenoiserConfig tiny_config() {
  DenoiserConfig config = DenoiserConfig::tiny();
  config.frames = 30;
  config.dropout = 0.0;
  return config;
}

// Three heads of 16 and three decoder layers: head order and the per-head RoPE are not
// hidden by a symmetric shape.
DenoiserConfig odd_config() {
  DenoiserConfig config;
  config.frames = 20;
  config.width = 48;
  config.heads = 3;
  config.layers = 3;
  config.feedforward = 80;
  config.dropout = 0.0;
  return config;
}

TEST(TorchReference, DenoiserOutputAndEveryGradientMatchPyTorch) {
  const std::vector<std::pair<std::string, DenoiserConfig>> configs = {{"tiny", tiny_config()},
                                                                       {"w48h3", odd_config()}};
  const fs::path root =
      fs::temp_directory_path() / ("dancerl_torch_ref_" + std::to_string(getpid()));
  std::vector<Denoiser<double>> models_d;
  models_d.reserve(configs.size());
  std::vector<Case> cases;
  std::vector<fs::path> dirs;
  for (const auto& [name, config] : configs) {
    models_d.emplace_back(config);
    cases.push_back(make_case(config, models_d.back().layout(), 41));
    dirs.push_back(root / name);
    write_case(cases.back(), models_d.back().layout(), dirs.back());
  }
  const bool ran = run_torch(dirs);
  std::vector<TorchResult> torch;
  for (size_t i = 0; i < cases.size(); ++i)
    torch.push_back(read_torch(cases[i], models_d[i].layout(), dirs[i]));
  fs::remove_all(root);
  ASSERT_TRUE(ran);
  for (size_t i = 0; i < cases.size(); ++i) {
    const std::string& name = configs[i].first;
    if (torch[i].x0_hat.empty() || torch[i].grads.empty()) continue;
    const Denoiser<float> model_f(configs[i].second);
    compare(models_d[i].layout(), run_cpp(models_d[i], cases[i]), torch[i], 1e-10,
            (name + " C++ double").c_str());
    compare(model_f.layout(), run_cpp(model_f, cases[i]), torch[i], 1e-4,
            (name + " C++ float").c_str());
  }
}

}  // namespace
}  // namespace dancerl::diffusion
