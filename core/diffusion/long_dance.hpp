#pragma once
// Dances longer than one window (docs/method.md "Long dances"; EDGE's long_ddim_sample and
// its long-form render): the music is cut into 5 s windows with a 2.5 s hop and all windows
// are denoised together as one batch; after every denoising step but the last, the
// overlapping part of window i+1 is overwritten by window i's (so neighbours agree), and at
// the end the windows' predictions are stitched: root position and contacts by a linear
// cross-fade over each overlap, rotations by slerp. Music of any length >= one window is
// accepted: the last window is padded by repeating the last music frame and the dance is cut
// back to the music's length.

#include <cstdint>
#include <functional>

#include "core/common/error.hpp"
#include "core/diffusion/foot_guidance.hpp"
#include "core/diffusion/sampler.hpp"
#include "core/motion/normalizer.hpp"

namespace dancerl::diffusion {

struct WindowLayout {
  Index frames = 0;   // length of the music and of the dance
  Index window = 0;   // frames per window (the model's)
  Index hop = 0;      // frames between window starts; overlap = window - hop
  Index windows = 0;  // 1 + ceil((frames - window) / hop)
  Index overlap() const { return window - hop; }
  Index padded_frames() const { return (windows - 1) * hop + window; }
};

// Fails when the music is shorter than one window or the hop does not give 0 < overlap <=
// hop (at most two windows share a frame).
Result<WindowLayout> window_layout(Index frames, Index window, Index hop);

// (frames x C) -> (windows*window x C): window i holds rows [i*hop, i*hop + window), the rows
// past the end repeat the last one.
Matrix<float> cut_windows(const Matrix<float>& sequence, const WindowLayout& layout);

// Copies rows [hop, hop + overlap) of window i into rows [0, overlap) of window i+1, in
// window order (EDGE: x[1:, :half] = x[:-1, half:]). x is (windows*window x C).
void copy_overlaps(Matrix<float>& x, const WindowLayout& layout);

// Denormalized EDGE frames of every window (windows*window x 151) -> one dance
// (layout.frames x 151): over an overlap of n frames, frame j blends window i (weight
// 1 - j/(n-1)) into window i+1 (weight j/(n-1)); rotations are slerped with the same weight
// and written back as 6D.
motion::RowMatrixXd stitch_windows(const motion::RowMatrixXd& windows, const WindowLayout& layout);

// The whole long-form sampling: music (frames x 35) of any length >= one window ->
// denormalized EDGE frames (frames x 151), the windows' final clamped predictions stitched.
// Music with a non-finite value or of the wrong width is an error, not a crash. `on_step`,
// when set, hears (steps done, steps in all) after each denoising step (a progress bar).
// `guidance`, when given, steers every window's prediction at every step (foot_guidance.hpp).
using StepCallback = std::function<void(int done, int total)>;
Result<motion::RowMatrixXd> generate_long_dance(Sampler<float>& sampler,
                                                nn::ParamsView<float> params,
                                                const motion::MinMaxNormalizer& normalizer,
                                                const Matrix<float>& music, uint64_t seed,
                                                Index hop = kWindowFrames / 2,
                                                const StepCallback& on_step = {},
                                                const FootGuidance* guidance = nullptr);

}  // namespace dancerl::diffusion
