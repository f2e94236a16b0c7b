#pragma once
// The pieces of core/control's files (policy_file.hpp, training_state.hpp), little-endian:
//   MlpConfig     i64 in | i64 out | u32 H | i64 hidden[H] | u8 activation | f64 output_init_scale
//   PolicyConfig  i64 observations | i64 actions | u32 H | i64 hidden[H] | u8 activation |
//                 f64 output_init_scale | f64 log_std_init | u8 learn_log_std
//   floats        u64 n | f32 values[n]
//   Adam state    i64 step | floats m | floats v
//   blob          u32 n | bytes[n]  (a normalizer's own bytes, with its own CRC)
// Readers check sizes against the bytes left, so a truncated file fails cleanly; `what`
// names the section in errors.

#include <span>
#include <string>

#include "core/common/binary_io.hpp"
#include "core/control/normalizer.hpp"
#include "core/control/policy.hpp"
#include "core/nn/optimizer.hpp"

namespace dancerl::control::file {

void put_mlp_config(ByteWriter& w, const MlpConfig& c);
Result<MlpConfig> get_mlp_config(ByteReader& r, const std::string& what);

void put_policy_config(ByteWriter& w, const PolicyConfig& c);
Result<PolicyConfig> get_policy_config(ByteReader& r);

void put_floats(ByteWriter& w, std::span<const float> values);
// Exactly `expected` values, all finite.
Result<nn::Buffer<float>> get_floats(ByteReader& r, uint64_t expected, const std::string& what);

void put_adam(ByteWriter& w, const nn::AdamState<float>& adam);
// The moments must have one value per parameter (AdamState::zeros before the first step).
Result<nn::AdamState<float>> get_adam(ByteReader& r, uint64_t parameters, const std::string& what);

void put_normalizer(ByteWriter& w, const RunningNormalizer& n);
Result<RunningNormalizer> get_normalizer(ByteReader& r, const std::string& source,
                                         const std::string& what);

// Checks the trailing CRC-32 and the magic; on success the reader is past the magic.
Status check_frame(std::span<const std::byte> bytes, std::span<const char> magic,
                   const std::string& kind);

}  // namespace dancerl::control::file
