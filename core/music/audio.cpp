#include "core/music/audio.hpp"

#include <fcntl.h>
#include <samplerate.h>
#include <sndfile.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <string_view>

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

// libsndfile 1.2.0 leaves mpg123's messages on (it never sets MPG123_QUIET): a file that is
// no WAV, FLAC, OGG or AIFF by its first bytes goes on to mpg123 (MP3 has no magic number),
// which writes "Note: ..." / "Warning: ..." lines to stderr, so an error would not be one
// line. While such a file is opened, read and closed, stderr points to /dev/null. This is
// process-wide (a mutex keeps two decodes from interleaving); the known formats skip it so
// that other threads' messages are lost only while an MP3 or an unknown file is decoded.
class QuietStderr {
 public:
  explicit QuietStderr(const std::string& path) {
    if (has_known_magic(path)) return;
    lock_ = std::unique_lock(mutex());
    std::fflush(stderr);
    saved_ = ::dup(STDERR_FILENO);
    const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
    if (saved_ >= 0 && null >= 0) ::dup2(null, STDERR_FILENO);
    if (null >= 0) ::close(null);
  }
  ~QuietStderr() {
    if (saved_ < 0) return;
    std::fflush(stderr);
    ::dup2(saved_, STDERR_FILENO);
    ::close(saved_);
  }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  static bool has_known_magic(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    char magic[4] = {};
    if (!in.read(magic, sizeof magic)) return false;
    const std::string_view m(magic, 4);
    return m == "RIFF" || m == "RF64" || m == "fLaC" || m == "OggS" || m == "FORM";
  }
  std::unique_lock<std::mutex> lock_;
  int saved_ = -1;
};

// An open file: stderr stays quiet (see above) until the file is closed (members are
// destroyed in reverse order).
struct OpenAudio {
  std::unique_ptr<QuietStderr> quiet;
  std::unique_ptr<SNDFILE, SndfileCloser> file;
  SNDFILE* get() const { return file.get(); }
};

// Opens `path` with libsndfile and checks what its header says (the checks
// decode_audio documents). Every command that takes music reaches the file through here.
Result<OpenAudio> open_audio(const std::string& path, SF_INFO& info) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return fail_file(path, "no such file");
  if (std::filesystem::is_directory(path, ec)) return fail_file(path, "is a directory");
  if (std::filesystem::file_size(path, ec) == 0) return fail_file(path, "empty file (zero length)");

  info = SF_INFO{};
  OpenAudio audio;
  audio.quiet = std::make_unique<QuietStderr>(path);
  audio.file.reset(sf_open(path.c_str(), SFM_READ, &info));
  if (!audio.file) {
    // The public codes name the problem; any other one (libsndfile's internal "not a
    // regular file" when mpg123 gives up on text, say) means the same for a regular file.
    const int code = sf_error(nullptr);
    const std::string why = code == SF_ERR_MALFORMED_FILE || code == SF_ERR_UNSUPPORTED_ENCODING
                                ? sf_strerror(nullptr)
                                : "Format not recognised.";
    return fail_file(path, "not a readable audio file (" + std::string(kAudioFormats) +
                               " are read; libsndfile: " + why + ")");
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
  return audio;
}

// Every frame of an opened file, channels interleaved: (frames x channels).
Result<std::vector<float>> read_interleaved(const std::string& path, SNDFILE* file,
                                            const SF_INFO& info) {
  std::vector<float> interleaved(static_cast<size_t>(info.frames) *
                                 static_cast<size_t>(info.channels));
  const sf_count_t read = sf_readf_float(file, interleaved.data(), info.frames);
  if (read != info.frames) {
    return fail_file(path, "truncated: read " + std::to_string(read) + " of " +
                               std::to_string(info.frames) + " frames the header declares");
  }
  return interleaved;
}

}  // namespace

Status check_audio(const std::string& path) {
  SF_INFO info;
  auto file = open_audio(path, info);
  if (!file) return std::unexpected(file.error());
  return {};
}

Result<Audio> decode_audio(const std::string& path) {
  SF_INFO info;
  Audio audio;
  {
    auto file = open_audio(path, info);
    if (!file) return std::unexpected(file.error());
    auto all = read_interleaved(path, file->get(), info);
    if (!all) return std::unexpected(all.error());
    audio.samples = std::move(*all);
  }  // closed: stderr is back
  audio.sample_rate = info.samplerate;
  const auto frames = static_cast<size_t>(info.frames);
  const auto channels = static_cast<size_t>(info.channels);
  const float scale = 1.0f / static_cast<float>(channels);
  // The channels' mean, in place: frame i reads from index i * channels >= i.
  for (size_t i = 0; i < frames; ++i) {
    float sum = 0.0f;
    for (size_t c = 0; c < channels; ++c) sum += audio.samples[i * channels + c];
    if (!std::isfinite(sum)) {
      return fail_file(path, "non-finite sample at frame " + std::to_string(i));
    }
    audio.samples[i] = sum * scale;
  }
  audio.samples.resize(frames);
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

Status write_as_wav(const std::string& from, const std::string& to) {
  SF_INFO info;
  std::vector<float> interleaved;
  {
    auto file = open_audio(from, info);
    if (!file) return std::unexpected(file.error());
    auto all = read_interleaved(from, file->get(), info);
    if (!all) return std::unexpected(all.error());
    interleaved = std::move(*all);
  }
  if (info.channels <= 2) return write_wav(to, interleaved, info.samplerate, info.channels);
  auto mono = decode_audio(from);  // more than two channels: their mean
  if (!mono) return std::unexpected(mono.error());
  return write_wav(to, mono->samples, mono->sample_rate, 1);
}

}  // namespace dancerl::music
