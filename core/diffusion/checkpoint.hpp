#pragma once
// The denoiser checkpoint: everything needed to resume pre-training or to sample, in one
// file, written to a temporary and renamed (write_file_atomic) so it is never half-written.
//
// Layout, little-endian:
//   magic "DNCCKPT\0" (8) | u32 version (2; version 1 files, without the music
//   normalizer, are still read)
//   config: i64 frames, motion_channels, music_channels, width, layers, heads, feedforward,
//           music_encoder_layers, time_hidden_multiplier | f64 dropout
//   u32 ParamLayout fingerprint of that config (names and shapes of every tensor)
//   u64 training seed | i64 step
//   u32 n | normalizer bytes (n, MinMaxNormalizer::to_bytes, with its own CRC)
//   u32 m | music normalizer bytes (m, 35 channels; m = 0: the model takes raw features)
//   u64 P (parameters) | f32 params[P]
//   u32 flags (bit 0: Adam state, bit 1: EMA weights)
//   [i64 adam step | f32 m[P] | f32 v[P]]  [f32 ema[P]]
//   u32 CRC-32 of every byte before it
// A weights-only checkpoint (flags 0) is what a published model needs.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/diffusion/denoiser.hpp"
#include "core/diffusion/training.hpp"
#include "core/motion/normalizer.hpp"

namespace dancerl::diffusion {

struct Checkpoint {
  DenoiserConfig config;
  motion::MinMaxNormalizer normalizer;  // 151 channels
  // The 35 music feature channels min/max-scaled to [-1, 1] as the model was trained
  // (MFCCs are in the hundreds, the one-hot columns 0/1); empty: raw features.
  motion::MinMaxNormalizer music_normalizer;
  TrainingState state;                  // adam.m / adam.v and ema may be empty
  uint64_t seed = 0;                    // the training run's seed (draws of later steps)

  // The weights to sample with: the EMA when there is one, else the parameters.
  std::span<const float> inference_params() const {
    return state.ema.empty() ? std::span<const float>(state.params)
                             : std::span<const float>(state.ema);
  }
};

// Music features (frames x 35, core/music) as the checkpoint's model takes them: scaled by
// its music normalizer (clipped to [-1, 1]), or unchanged when it has none.
Matrix<float> music_input(const Checkpoint& checkpoint, const Matrix<float>& features);

// "width 128, 4 layers, 4 heads, FF 256, 2 encoder layers, 150 frames, ..." for messages.
std::string describe(const DenoiserConfig& config);

std::vector<std::byte> checkpoint_to_bytes(const Checkpoint& checkpoint);
// Every field is checked (checksum first, then the config, the layout fingerprint, sizes,
// the normalizer, finite values); `source` names the file in the error.
Result<Checkpoint> checkpoint_from_bytes(std::span<const std::byte> bytes,
                                         const std::string& source);

Status save_checkpoint(const std::string& path, const Checkpoint& checkpoint);
Result<Checkpoint> load_checkpoint(const std::string& path);

// A loaded checkpoint against the config a command expects (its flags): an error naming
// both when they differ.
Status check_config(const Checkpoint& checkpoint, const DenoiserConfig& expected,
                    const std::string& source);

}  // namespace dancerl::diffusion
