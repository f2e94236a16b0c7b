#pragma once
// Audio in and out: decode any file libsndfile reads (WAV, FLAC, OGG Vorbis / Opus, MP3)
// to mono float, resample with libsamplerate, and write 16-bit PCM WAV. Every command that
// takes music opens it through decode_audio / check_audio, so one file gets the same error
// line from each of them.

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/common/error.hpp"

namespace dancerl::music {

// The analysis rate of the EDGE features: 15360 Hz = 30 fps × hop 512.
inline constexpr int kSampleRate = 15360;

// The formats named in the error for a file that is none of them (libsndfile 1.2 reads
// more: AIFF, AU, CAF, ...).
inline constexpr std::string_view kAudioFormats = "WAV, FLAC, OGG, MP3";

// Mono audio; samples nominally in [-1, 1].
struct Audio {
  std::vector<float> samples;  // (frames)
  int sample_rate = 0;         // Hz
  double duration_s() const {
    return sample_rate > 0 ? static_cast<double>(samples.size()) / sample_rate : 0.0;
  }
};

// Decodes `path` and averages its channels into mono, at the file's own rate.
// Fails with "path: problem" on a missing file, bytes that are not audio, a truncated
// file (fewer frames than the header declares), zero length, a sample rate outside
// [1000, 384000] Hz, or non-finite samples.
Result<Audio> decode_audio(const std::string& path);

// The checks of decode_audio that need no decoding (file, header, rate, channels, length,
// WAV truncation), with the same messages: for commands that hand the file to another
// program (ffmpeg) and want the same error line as the ones that decode it.
Status check_audio(const std::string& path);

// Decodes `from` (any format above) and writes it as 16-bit PCM WAV at its own rate,
// keeping one or two channels (more are mixed to mono): music beside an export for tools
// that read WAV only.
Status write_as_wav(const std::string& from, const std::string& to);

// Resamples mono audio to `to_rate` Hz with libsamplerate's SRC_SINC_MEDIUM_QUALITY
// (121 dB SNR, 90% of the band kept; BEST is 4× slower: ~1 s per 30 s of 44.1 kHz here).
// Returns the input unchanged when the rates match.
Result<Audio> resample(const Audio& audio, int to_rate);

// decode_audio, then resample to kSampleRate: what the feature extractor needs.
Result<Audio> load_music(const std::string& path);

// Writes 16-bit PCM WAV. `samples` are interleaved when channels == 2; values are clipped
// to [-1, 1] and scaled by 32767 with rounding. The bytes depend only on the arguments
// (no timestamps, no extra chunks), and the file appears whole or not at all
// (write-to-temporary-then-rename).
Status write_wav(const std::string& path, std::span<const float> samples, int sample_rate,
                 int channels = 1);

}  // namespace dancerl::music
