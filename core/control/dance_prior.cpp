#include "core/control/dance_prior.hpp"

#include <array>

#include "core/common/binary_io.hpp"
#include "core/common/checksum.hpp"
#include "core/control/file_sections.hpp"

namespace dancerl::control {

namespace {

constexpr std::array<char, 8> kMagic = {'D', 'N', 'C', 'D', 'P', 'R', 'I', '\0'};
constexpr uint32_t kFormat = 1;
constexpr uint64_t kPriorStream = 0xda9ceULL;

// Rows `rows` of m, in that order.
Matrix<float> gather_rows(const Matrix<float>& m, std::span<const Index> rows) {
  Matrix<float> out(static_cast<Index>(rows.size()), m.cols());
  for (size_t i = 0; i < rows.size(); ++i) out.row(static_cast<Index>(i)) = m.row(rows[i]);
  return out;
}

// `count` row indices below `n`, drawn from the prior's stream.
std::vector<Index> draw_rows(Rng& rng, Index count, Index n) {
  std::vector<Index> rows(static_cast<size_t>(count));
  for (Index& r : rows) r = static_cast<Index>(rng.next_below(static_cast<uint64_t>(n)));
  return rows;
}

}  // namespace

Result<DancePrior> new_dance_prior(const DancePriorConfig& config, Index features,
                                   const Matrix<float>& real, uint64_t seed) {
  if (features < 1 || real.rows() < 1 || real.cols() != 2 * features)
    return fail("dance prior: " + std::to_string(real.rows()) + " real transitions of width " +
                std::to_string(real.cols()) + ", expected 2 x " + std::to_string(features));
  DancePrior p;
  p.config = MlpConfig{.in = 2 * features, .out = 1, .hidden = config.hidden};
  if (auto v = p.config.validate(); !v) return fail("dance prior: " + v.error().message);
  const Discriminator<float> disc(p.config);
  p.disc.params = disc.initial_params(seed);
  p.disc.adam = nn::AdamState<float>::zeros(disc.layout().size());
  p.normalizer = RunningNormalizer(p.config.in);
  p.normalizer.update(real);
  p.rng = Rng{nn::mix64(seed ^ kPriorStream), 0};
  return p;
}

std::vector<double> dance_style_rewards(const DancePrior& prior, const Matrix<float>& fake,
                                        std::span<const Index> rows) {
  const Discriminator<float> disc(prior.config);
  const std::vector<double> r = style_rewards(disc, std::span<const float>(prior.disc.params),
                                              prior.normalizer.normalize(fake));
  std::vector<double> means;
  size_t at = 0;
  for (const Index n : rows) {
    double sum = 0;
    for (Index i = 0; i < n; ++i) sum += r[at++];
    means.push_back(n > 0 ? sum / static_cast<double>(n) : 0.0);
  }
  return means;
}

DiscStats train_dance_prior(const DancePriorConfig& config, DancePrior& prior,
                            const Matrix<float>& real, const Matrix<float>& fake, int steps,
                            nn::ThreadPool* pool) {
  const Discriminator<float> disc(prior.config);
  const Matrix<float> fake_normalized = prior.normalizer.normalize(fake);
  DiscStats mean;
  for (int k = 0; k < steps; ++k) {
    const std::vector<Index> real_rows = draw_rows(prior.rng, config.minibatch, real.rows());
    const std::vector<Index> fake_rows = draw_rows(prior.rng, config.minibatch, fake.rows());
    const DiscStats d = discriminator_update(
        config.discriminator, disc, std::span<float>(prior.disc.params), prior.disc.adam,
        prior.normalizer.normalize(gather_rows(real, real_rows)),
        gather_rows(fake_normalized, fake_rows), pool);
    ++prior.steps;
    for (auto [sum, value] :
         {std::pair{&mean.loss, d.loss}, std::pair{&mean.least_squares, d.least_squares},
          std::pair{&mean.gradient_penalty, d.gradient_penalty},
          std::pair{&mean.real_mean, d.real_mean}, std::pair{&mean.fake_mean, d.fake_mean},
          std::pair{&mean.accuracy, d.accuracy}, std::pair{&mean.grad_norm, d.grad_norm}})
      *sum += value / steps;
  }
  prior.normalizer.update(fake);
  return mean;
}

std::vector<std::byte> dance_prior_to_bytes(const DancePrior& p) {
  const Discriminator<float> disc(p.config);
  ByteWriter w;
  w.bytes().reserve(4096);
  w.put_span(std::span<const char>(kMagic));
  w.put<uint32_t>(kFormat);
  file::put_mlp_config(w, p.config);
  w.put<uint32_t>(disc.layout().fingerprint());
  w.put<int64_t>(p.steps);
  w.put<uint64_t>(p.rng.seed);
  w.put<uint64_t>(p.rng.counter);
  file::put_floats(w, std::span<const float>(p.disc.params.data(), p.disc.params.size()));
  file::put_adam(w, p.disc.adam);
  file::put_normalizer(w, p.normalizer);
  w.put<uint32_t>(crc32(w.bytes()));
  return std::move(w.bytes());
}

Result<DancePrior> dance_prior_from_bytes(std::span<const std::byte> bytes,
                                          const std::string& source, Index features) {
  if (auto frame = file::check_frame(bytes, kMagic, "dance prior"); !frame)
    return fail_file(source, frame.error().message);
  ByteReader r(bytes.first(bytes.size() - 4).subspan(kMagic.size()));
  const auto format = r.get<uint32_t>();
  if (!r.ok() || format != kFormat)
    return fail_file(source, "unsupported dance prior format " + std::to_string(format));
  DancePrior p;
  auto config = file::get_mlp_config(r, "discriminator config");
  if (!config) return fail_file(source, config.error().message);
  p.config = *config;
  if (p.config.in != 2 * features || p.config.out != 1)
    return fail_file(source, "the discriminator takes " + std::to_string(p.config.in) +
                                 " inputs per transition; the motion layout has 2 x " +
                                 std::to_string(features) + " AMP features (it does not fit)");
  const Discriminator<float> disc(p.config);
  const auto fingerprint = r.get<uint32_t>();
  p.steps = r.get<int64_t>();
  p.rng.seed = r.get<uint64_t>();
  p.rng.counter = r.get<uint64_t>();
  if (!r.ok() || fingerprint != disc.layout().fingerprint() || p.steps < 0)
    return fail_file(source, "truncated header, or a parameter layout this build does not know");
  const auto size = static_cast<uint64_t>(disc.layout().size());
  auto params = file::get_floats(r, size, "discriminator parameters");
  if (!params) return fail_file(source, params.error().message);
  p.disc.params = std::move(*params);
  auto adam = file::get_adam(r, size, "discriminator");
  if (!adam) return fail_file(source, adam.error().message);
  p.disc.adam = std::move(*adam);
  auto normalizer = file::get_normalizer(r, source, "transition normalizer");
  if (!normalizer) return std::unexpected(normalizer.error());
  if (normalizer->channels() != p.config.in)
    return fail_file(source, "the transition normalizer's width does not match the discriminator");
  p.normalizer = std::move(*normalizer);
  if (r.remaining() != 0) return fail_file(source, "unexpected trailing bytes");
  return p;
}

Status save_dance_prior(const std::string& path, const DancePrior& prior) {
  return write_file_atomic(path, dance_prior_to_bytes(prior));
}

Result<DancePrior> load_dance_prior(const std::string& path, Index features) {
  auto bytes = read_file_bytes(path);
  if (!bytes) return std::unexpected(bytes.error());
  return dance_prior_from_bytes(*bytes, path, features);
}

}  // namespace dancerl::control
