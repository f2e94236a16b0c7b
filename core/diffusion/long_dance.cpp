#include "core/diffusion/long_dance.hpp"

#include <cmath>
#include <cstdio>

#include "core/motion/edge_frame.hpp"
#include "core/motion/rotation.hpp"

namespace dancerl::diffusion {

Result<WindowLayout> window_layout(Index frames, Index window, Index hop) {
  if (window <= 0 || hop <= 0 || hop >= window || window - hop > hop)
    return fail("long dance: hop " + std::to_string(hop) + " with window " +
                std::to_string(window) + " must give 0 < overlap <= hop");
  if (frames < window) {
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, "%.2f s", static_cast<double>(frames) / 30.0);
    return fail("the music is " + std::to_string(frames) + " frames (" + seconds +
                " at 30 fps), shorter than one " + std::to_string(window) + "-frame window");
  }
  WindowLayout layout{frames, window, hop, 1 + (frames - window + hop - 1) / hop};
  return layout;
}

Matrix<float> cut_windows(const Matrix<float>& sequence, const WindowLayout& layout) {
  DANCERL_NN_CHECK(sequence.rows() == layout.frames, "cut_windows: rows != layout.frames");
  Matrix<float> out(layout.windows * layout.window, sequence.cols());
  for (Index i = 0; i < layout.windows; ++i)
    for (Index r = 0; r < layout.window; ++r)
      out.row(i * layout.window + r) =
          sequence.row(std::min(i * layout.hop + r, layout.frames - 1));
  return out;
}

void copy_overlaps(Matrix<float>& x, const WindowLayout& layout) {
  DANCERL_NN_CHECK(x.rows() == layout.windows * layout.window, "copy_overlaps: rows");
  for (Index i = 0; i + 1 < layout.windows; ++i)
    x.middleRows((i + 1) * layout.window, layout.overlap()) =
        x.middleRows(i * layout.window + layout.hop, layout.overlap());
}

motion::RowMatrixXd stitch_windows(const motion::RowMatrixXd& windows, const WindowLayout& layout) {
  DANCERL_NN_CHECK(
      windows.rows() == layout.windows * layout.window && windows.cols() == motion::kEdgeFrameSize,
      "stitch_windows: not (windows*window x 151)");
  const Index n = layout.windows, window = layout.window, hop = layout.hop;
  const Index overlap = layout.overlap();
  motion::RowMatrixXd out(layout.padded_frames(), motion::kEdgeFrameSize);
  // Frames covered by one window only.
  for (Index i = 0; i < n; ++i)
    for (Index r = (i == 0 ? 0 : overlap); r < (i + 1 == n ? window : hop); ++r)
      out.row(i * hop + r) = windows.row(i * window + r);
  // Overlaps: window i's rows [hop, hop + overlap) meet window i+1's rows [0, overlap).
  for (Index i = 0; i + 1 < n; ++i) {
    for (Index j = 0; j < overlap; ++j) {
      const double w =
          overlap == 1 ? 0.5 : static_cast<double>(j) / static_cast<double>(overlap - 1);
      const auto left = windows.row(i * window + hop + j);
      const auto right = windows.row((i + 1) * window + j);
      auto frame = out.row((i + 1) * hop + j);
      frame = (1.0 - w) * left + w * right;  // contacts and root; rotations replaced below
      for (int joint = 0; joint < motion::kNumJoints; ++joint) {
        const Index col = motion::kEdgeRotationOffset + 6 * joint;
        const motion::Vec6 a = left.segment<6>(col).transpose();
        const motion::Vec6 b = right.segment<6>(col).transpose();
        const motion::Quat q = motion::slerp(motion::matrix_to_quat(motion::sixd_to_matrix(a)),
                                             motion::matrix_to_quat(motion::sixd_to_matrix(b)), w);
        frame.segment<6>(col) = motion::matrix_to_6d(motion::quat_to_matrix(q)).transpose();
      }
    }
  }
  return out.topRows(layout.frames);
}

Result<motion::RowMatrixXd> generate_long_dance(Sampler<float>& sampler,
                                                nn::ParamsView<float> params,
                                                const motion::MinMaxNormalizer& normalizer,
                                                const Matrix<float>& music, uint64_t seed,
                                                Index hop, const StepCallback& on_step,
                                                const FootGuidance* guidance) {
  const DenoiserConfig& config = sampler.denoiser().config();
  if (music.cols() != config.music_channels)
    return fail("music features have " + std::to_string(music.cols()) + " channels, the model " +
                std::to_string(config.music_channels));
  for (Index r = 0; r < music.rows(); ++r)
    for (Index c = 0; c < music.cols(); ++c)
      if (!std::isfinite(music(r, c)))
        return fail("music features: non-finite value at frame " + std::to_string(r) +
                    ", channel " + std::to_string(c));
  if (normalizer.channels() != config.motion_channels)
    return fail("normalizer has " + std::to_string(normalizer.channels()) +
                " channels, the model " + std::to_string(config.motion_channels));
  const auto layout = window_layout(music.rows(), config.frames, hop);
  if (!layout) return std::unexpected(layout.error());
  const Matrix<float> windows = cut_windows(music, *layout);
  SampleOptions<float> options;
  options.record_latents = false;
  const int steps = sampler.config().steps;
  options.after_step = [&](int step, Matrix<float>& x_prev) {
    if (step + 1 < steps) copy_overlaps(x_prev, *layout);
    if (on_step) on_step(step + 1, steps);
  };
  if (guidance != nullptr)
    options.guide = [guidance](int, const Matrix<float>& x0, Matrix<float>& dx0) {
      guidance->prediction_step(x0, dx0);
    };
  const Chain<float> chain = sampler.sample(params, windows, seed, options);
  const motion::RowMatrixXd denormalized =
      normalizer.denormalize(motion::RowMatrixXd(chain.x0_hat.cast<double>()));
  return stitch_windows(denormalized, *layout);
}

}  // namespace dancerl::diffusion
