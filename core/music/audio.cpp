#include "core/music/audio.hpp"

#include <samplerate.h>
#include <sndfile.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>

#include "core/common/binary_io.hpp"

namespace dancerl::music {
namespace {

constexpr int kMinSampleRate = 1000;
constexpr int kMaxSampleRate = 384000;
constexpr int kMaxChannels = 64;

uint32_t le32(const unsigned char* p) {
  return uint32_t{p[0]} | uint32_t{p[1]} << 8 | uint32_t{p[2]} << 16 | uint32_t{p[3]} << 24;
}

// libsndfile quietly shortens a WAV whose data chunk runs past the end of the file (it
// logs "data : N (should be M)" and reads what is there), so a cut-off download would pass
// unnoticed. Walk the RIFF chunks ourselves and compare the data chunk's declared size with
// the bytes present. Returns an empty string when the file is fine or not a RIFF WAV.
std::string wav_truncation(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char header[12];
  if (!in.read(reinterpret_cast<char*>(header), sizeof header)) return {};
  if (std::memcmp(header, "RIFF", 4) != 0 || std::memcmp(header + 8, "WAVE", 4) != 0) return {};
  const auto file_size = static_cast<uint64_t>(std::filesystem::file_size(path));
  uint64_t offset = 12;
  while (offset + 8 <= file_size) {
    unsigned char chunk[8];
    in.seekg(static_cast<std::streamoff>(offset));
    if (!in.read(reinterpret_cast<char*>(chunk), sizeof chunk)) return {};
    const uint64_t size = le32(chunk + 4);
    const uint64_t available = file_size - offset - 8;
    if (std::memcmp(chunk, "data", 4) == 0) {
      // 0 and 0xFFFFFFFF mark a stream whose length was unknown when written.
      if (size == 0xFFFFFFFFu || size == 0 || size <= available) return {};
      return "truncated: the data chunk declares " + std::to_string(size) +
             " bytes but the file holds " + std::to_string(available);
    }
    offset += 8 + size + (size & 1);  // chunks are padded to an even size
  }
  return {};
}

struct SndfileCloser {
  void operator()(SNDFILE* f) const { sf_close(f); }
};

}  // namespace

Result<Audio> decode_audio(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return fail_file(path, "no such file");
  if (std::filesystem::is_directory(path, ec)) return fail_file(path, "is a directory");
  if (std::filesystem::file_size(path, ec) == 0) return fail_file(path, "empty file (zero length)");

  SF_INFO info{};
  std::unique_ptr<SNDFILE, SndfileCloser> file(sf_open(path.c_str(), SFM_READ, &info));
  if (!file) {
    return fail_file(
        path, std::string("not a readable audio file (libsndfile: ") + sf_strerror(nullptr) + ")");
  }
  if (info.samplerate < kMinSampleRate || info.samplerate > kMaxSampleRate) {
    return fail_file(path, "absurd sample rate " + std::to_string(info.samplerate) +
                               " Hz (expected " + std::to_string(kMinSampleRate) + ".." +
                               std::to_string(kMaxSampleRate) + ")");
  }
  if (info.channels < 1 || info.channels > kMaxChannels) {
    return fail_file(path, "unsupported channel count " + std::to_string(info.channels));
  }
  if (info.frames <= 0) return fail_file(path, "no audio samples (zero length)");
  if (const auto why = wav_truncation(path); !why.empty()) return fail_file(path, why);

  const auto frames = static_cast<size_t>(info.frames);
  const auto channels = static_cast<size_t>(info.channels);
  std::vector<float> interleaved(frames * channels);
  const sf_count_t read = sf_readf_float(file.get(), interleaved.data(), info.frames);
  if (read != info.frames) {
    return fail_file(path, "truncated: read " + std::to_string(read) + " of " +
                               std::to_string(info.frames) + " frames the header declares");
  }

  Audio audio;
  audio.sample_rate = info.samplerate;
  audio.samples.resize(frames);
  const float scale = 1.0f / static_cast<float>(channels);
  for (size_t i = 0; i < frames; ++i) {
    float sum = 0.0f;
    for (size_t c = 0; c < channels; ++c) sum += interleaved[i * channels + c];
    if (!std::isfinite(sum)) {
      return fail_file(path, "non-finite sample at frame " + std::to_string(i));
    }
    audio.samples[i] = sum * scale;
  }
  return audio;
}

Result<Audio> resample(const Audio& audio, int to_rate) {
  if (to_rate < kMinSampleRate || to_rate > kMaxSampleRate || audio.sample_rate <= 0) {
    return fail("resample: bad rates " + std::to_string(audio.sample_rate) + " -> " +
                std::to_string(to_rate) + " Hz");
  }
  if (audio.sample_rate == to_rate) return audio;
  const double ratio = static_cast<double>(to_rate) / audio.sample_rate;
  Audio out;
  out.sample_rate = to_rate;
  // src_simple writes at most ceil(n·ratio) frames; a little slack costs nothing.
  out.samples.resize(static_cast<size_t>(std::ceil(audio.samples.size() * ratio)) + 16);
  SRC_DATA data{};
  data.data_in = audio.samples.data();
  data.input_frames = static_cast<long>(audio.samples.size());
  data.data_out = out.samples.data();
  data.output_frames = static_cast<long>(out.samples.size());
  data.src_ratio = ratio;
  if (const int err = src_simple(&data, SRC_SINC_MEDIUM_QUALITY, 1); err != 0) {
    return fail(std::string("resample: libsamplerate: ") + src_strerror(err));
  }
  out.samples.resize(static_cast<size_t>(data.output_frames_gen));
  return out;
}

Result<Audio> load_music(const std::string& path) {
  auto audio = decode_audio(path);
  if (!audio) return audio;
  auto out = resample(*audio, kSampleRate);
  if (!out) return fail_file(path, out.error().message);
  return out;
}

Status write_wav(const std::string& path, std::span<const float> samples, int sample_rate,
                 int channels) {
  if (channels != 1 && channels != 2) {
    return fail_file(path, "write_wav: channels must be 1 or 2, got " + std::to_string(channels));
  }
  if (sample_rate < kMinSampleRate || sample_rate > kMaxSampleRate) {
    return fail_file(path, "write_wav: absurd sample rate " + std::to_string(sample_rate));
  }
  if (samples.size() % static_cast<size_t>(channels) != 0) {
    return fail_file(path, "write_wav: sample count is not a multiple of the channel count");
  }
  const uint64_t data_bytes = samples.size() * sizeof(int16_t);
  if (data_bytes > 0xFFFFFFFFull - 36) return fail_file(path, "write_wav: too long for WAV");

  // Canonical 44-byte header: RIFF, "fmt " (PCM, 16 bits), "data".
  ByteWriter w;
  w.bytes().reserve(44 + data_bytes);
  const auto tag = [&](const char* s) { w.put_span(std::span<const char>(s, 4)); };
  const auto ch = static_cast<uint16_t>(channels);
  tag("RIFF");
  w.put<uint32_t>(static_cast<uint32_t>(36 + data_bytes));
  tag("WAVE");
  tag("fmt ");
  w.put<uint32_t>(16);
  w.put<uint16_t>(1);  // WAVE_FORMAT_PCM
  w.put<uint16_t>(ch);
  w.put<uint32_t>(static_cast<uint32_t>(sample_rate));
  w.put<uint32_t>(static_cast<uint32_t>(sample_rate) * ch * 2);  // bytes per second
  w.put<uint16_t>(static_cast<uint16_t>(ch * 2));                // block align
  w.put<uint16_t>(16);
  tag("data");
  w.put<uint32_t>(static_cast<uint32_t>(data_bytes));
  for (const float x : samples) {
    const float clipped = std::isfinite(x) ? std::clamp(x, -1.0f, 1.0f) : 0.0f;
    w.put<int16_t>(static_cast<int16_t>(std::lround(clipped * 32767.0f)));
  }
  return write_file_atomic(path, w.bytes());
}

}  // namespace dancerl::music
