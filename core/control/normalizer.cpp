#include "core/control/normalizer.hpp"

#include <array>
#include <cmath>
#include <cstring>

#include "core/common/binary_io.hpp"
#include "core/common/checksum.hpp"

namespace dancerl::control {

namespace {

constexpr std::array<char, 8> kMagic = {'D', 'N', 'C', 'R', 'M', 'S', '\0', '\0'};
constexpr Index kMaxChannels = Index{1} << 20;

}  // namespace

RunningNormalizer::RunningNormalizer(Index channels, const Config& config)
    : config_(config),
      mean_(static_cast<size_t>(channels), 0.0),
      var_(static_cast<size_t>(channels), 1.0),
      count_(config.initial_count) {}

template <class T>
void RunningNormalizer::update(const Matrix<T>& batch) {
  if (frozen_ || batch.rows() == 0) return;
  DANCERL_NN_CHECK(batch.cols() == channels(), "RunningNormalizer::update width");
  const auto n_b = static_cast<double>(batch.rows());
  const double total = count_ + n_b;
  for (Index c = 0; c < channels(); ++c) {
    double sum = 0.0;
    for (Index r = 0; r < batch.rows(); ++r) sum += static_cast<double>(batch(r, c));
    const double mean_b = sum / n_b;
    double squares = 0.0;
    for (Index r = 0; r < batch.rows(); ++r) {
      const double d = static_cast<double>(batch(r, c)) - mean_b;
      squares += d * d;
    }
    const double var_b = squares / n_b;
    const auto i = static_cast<size_t>(c);
    const double delta = mean_b - mean_[i];
    const double m2 = var_[i] * count_ + var_b * n_b + delta * delta * count_ * n_b / total;
    mean_[i] += delta * n_b / total;
    var_[i] = m2 / total;
  }
  count_ = total;
}

template <class T>
Matrix<T> RunningNormalizer::normalize(const Matrix<T>& x) const {
  DANCERL_NN_CHECK(x.cols() == channels(), "RunningNormalizer::normalize width");
  Matrix<T> y(x.rows(), x.cols());
  for (Index c = 0; c < channels(); ++c) {
    const auto i = static_cast<size_t>(c);
    const double scale = 1.0 / std::sqrt(var_[i] + config_.epsilon);
    for (Index r = 0; r < x.rows(); ++r) {
      const double v = (static_cast<double>(x(r, c)) - mean_[i]) * scale;
      y(r, c) = static_cast<T>(std::clamp(v, -config_.clip, config_.clip));
    }
  }
  return y;
}

std::vector<std::byte> RunningNormalizer::to_bytes() const {
  ByteWriter w;
  w.put_span(std::span<const char>(kMagic));
  w.put<int64_t>(channels());
  for (const double v : {config_.clip, config_.epsilon, config_.initial_count, count_})
    w.put<double>(v);
  w.put<uint8_t>(frozen_ ? 1 : 0);
  w.put_span(std::span<const double>(mean_));
  w.put_span(std::span<const double>(var_));
  w.put<uint32_t>(crc32(w.bytes()));
  return std::move(w.bytes());
}

Result<RunningNormalizer> RunningNormalizer::from_bytes(std::span<const std::byte> bytes,
                                                        const std::string& source) {
  if (bytes.size() < kMagic.size() + 4 || std::memcmp(bytes.data(), kMagic.data(), 8) != 0)
    return fail_file(source, "not a running normalizer (bad magic)");
  uint32_t stored = 0;
  std::memcpy(&stored, bytes.data() + bytes.size() - 4, 4);
  if (stored != crc32(bytes.first(bytes.size() - 4)))
    return fail_file(source, "normalizer: bad checksum (corrupt or truncated)");
  ByteReader r(bytes.subspan(kMagic.size()));
  const auto channels = r.get<int64_t>();
  RunningNormalizer n;
  n.config_.clip = r.get<double>();
  n.config_.epsilon = r.get<double>();
  n.config_.initial_count = r.get<double>();
  n.count_ = r.get<double>();
  const auto frozen = r.get<uint8_t>();
  if (!r.ok() || channels < 0 || channels > kMaxChannels || frozen > 1)
    return fail_file(source, "normalizer: bad header");
  if (r.remaining() != static_cast<size_t>(channels) * 16 + 4)
    return fail_file(
        source, "normalizer: size does not match its " + std::to_string(channels) + " channels");
  n.frozen_ = frozen == 1;
  n.mean_.resize(static_cast<size_t>(channels));
  n.var_.resize(static_cast<size_t>(channels));
  r.get_span(std::span<double>(n.mean_));
  r.get_span(std::span<double>(n.var_));
  const bool config_ok = n.config_.clip > 0 && n.config_.epsilon >= 0 &&
                         n.config_.initial_count >= 0 && std::isfinite(n.config_.clip) &&
                         std::isfinite(n.count_) && n.count_ >= 0;
  if (!config_ok) return fail_file(source, "normalizer: bad clip, epsilon or count");
  for (size_t i = 0; i < n.mean_.size(); ++i)
    if (!std::isfinite(n.mean_[i]) || !std::isfinite(n.var_[i]) || n.var_[i] < 0)
      return fail_file(source, "normalizer: channel " + std::to_string(i) +
                                   " has a non-finite mean or a bad variance");
  return n;
}

template void RunningNormalizer::update<float>(const Matrix<float>&);
template void RunningNormalizer::update<double>(const Matrix<double>&);
template Matrix<float> RunningNormalizer::normalize<float>(const Matrix<float>&) const;
template Matrix<double> RunningNormalizer::normalize<double>(const Matrix<double>&) const;

}  // namespace dancerl::control
