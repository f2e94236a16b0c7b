#include "core/music/features.hpp"

#include <cmath>
#include <numbers>

#include "core/music/audio.hpp"
#include "core/music/onset.hpp"
#include "core/music/spectrum.hpp"

namespace dancerl::music {
namespace {

// Orthonormal DCT-II rows 0..count−1 over `size` inputs (scipy.fft.dct(norm="ortho")):
// c_k = s_k·Σ_n x_n·cos(π·k·(2n + 1)/(2N)), s_0 = √(1/N), s_k = √(2/N).
RowMatrixF dct_matrix(int count, int size) {
  RowMatrixF m(count, size);
  for (int k = 0; k < count; ++k) {
    const double scale = std::sqrt((k == 0 ? 1.0 : 2.0) / size);
    for (int n = 0; n < size; ++n) {
      m(k, n) =
          static_cast<float>(scale * std::cos(std::numbers::pi * k * (2 * n + 1) / (2.0 * size)));
    }
  }
  return m;
}

// A frame whose mel power is this far below the loudest frame's has no pitch to speak of.
constexpr float kChromaSilenceDb = 80.0f;

}  // namespace

const std::array<std::string_view, kFeatureDim>& feature_column_names() {
  static const std::array<std::string_view, kFeatureDim> names = {
      "envelope", "mfcc_0",    "mfcc_1",   "mfcc_2",    "mfcc_3",   "mfcc_4",     "mfcc_5",
      "mfcc_6",   "mfcc_7",    "mfcc_8",   "mfcc_9",    "mfcc_10",  "mfcc_11",    "mfcc_12",
      "mfcc_13",  "mfcc_14",   "mfcc_15",  "mfcc_16",   "mfcc_17",  "mfcc_18",    "mfcc_19",
      "chroma_C", "chroma_C#", "chroma_D", "chroma_D#", "chroma_E", "chroma_F",   "chroma_F#",
      "chroma_G", "chroma_G#", "chroma_A", "chroma_A#", "chroma_B", "onset_peak", "beat"};
  return names;
}

Result<MusicFeatures> compute_features(std::span<const float> samples,
                                       const BeatTrackerConfig& beats) {
  const int frames = static_cast<int>(samples.size() / kHopLength);
  if (frames < 1) {
    return fail("music features: " + std::to_string(samples.size()) +
                " samples is less than one frame (" + std::to_string(kHopLength) + ")");
  }
  // Rows 0 .. kOnsetLeadFrames−1 are the frames before the signal that the envelope needs.
  FrameSpectra spectra = analyze_frames(samples, -kOnsetLeadFrames, frames + kOnsetLeadFrames);
  const Eigen::VectorXf frame_power = spectra.mel_power.rowwise().sum();
  const auto novelty = beat_novelty(spectra.mel_power, frames);
  RowMatrixF& mel_db = spectra.mel_power;
  power_to_db(mel_db);

  MusicFeatures out;
  out.frames = frames;
  out.values = FeatureMatrix::Zero(frames, kFeatureDim);

  const auto envelope = onset_envelope(mel_db, frames);
  for (int i = 0; i < frames; ++i) out.values(i, kColumnEnvelope) = envelope[i];

  static const RowMatrixF dct = dct_matrix(kMfccCount, kMelBands);
  out.values.middleCols(kColumnMfcc, kMfccCount) =
      mel_db.bottomRows(frames) * dct.transpose();  // (frames x 128)·(128 x 20)

  const float loudest = frame_power.maxCoeff();
  const float silence = loudest * std::pow(10.0f, -kChromaSilenceDb / 10.0f);
  for (int i = 0; i < frames; ++i) {
    const int row = i + kOnsetLeadFrames;
    const float peak = spectra.chroma_energy.row(row).maxCoeff();
    if (frame_power[row] > silence && peak > 0.0f) {
      out.values.row(i).segment(kColumnChroma, kChromaBins) = spectra.chroma_energy.row(row) / peak;
    }
  }

  out.onset_peak_frames = pick_onset_peaks(envelope);
  for (const int f : out.onset_peak_frames) out.values(f, kColumnOnsetPeak) = 1.0f;

  BeatTrackerConfig config = beats;
  config.fps = kFps;
  config.envelope_start_frame = -1.0;  // beat_novelty starts at frame −1
  const BeatTrack track = track_beats(novelty, config);
  out.beat_times_s = track.beat_times_s;
  out.tempo_bpm = track.tempo_bpm;
  for (const int f : track.beat_frames) out.values(std::min(f, frames - 1), kColumnBeat) = 1.0f;
  return out;
}

Result<MusicFeatures> load_music_features(const std::string& path, const BeatTrackerConfig& beats) {
  auto audio = load_music(path);
  if (!audio) return std::unexpected(audio.error());
  auto features = compute_features(audio->samples, beats);
  if (!features) return fail_file(path, features.error().message);
  return features;
}

}  // namespace dancerl::music
