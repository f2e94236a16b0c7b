#pragma once
// The 35-d EDGE "baseline" music feature, one row per frame at 30 fps (sample rate
// 15360 Hz, hop 512), in EDGE's column order:
//
//   column  0       onset-strength envelope (librosa.onset.onset_strength: mean positive
//                   dB-mel flux, ≥ 0, in dB)
//   columns 1..20   MFCC 0..19 (DCT-II, orthonormal, of the 128-band dB mel spectrogram
//                   floored at max − 80 dB; librosa.feature.mfcc's definition)
//   columns 21..32  chroma C, C#, D, D#, E, F, F#, G, G#, A, A#, B (librosa chroma_stft:
//                   chroma filterbank · |STFT|², each frame divided by its maximum, so the
//                   strongest pitch class is 1; frames more than 80 dB below the loudest
//                   frame of the track are all zeros instead of normalized noise)
//   column  33      onset peak, one-hot (pick_onset_peaks on column 0)
//   column  34      beat, one-hot: the nearest frame of each beat of track_beats, run on
//                   beat_novelty() (a loudness-compressed variant of column 0; onset.hpp
//                   says why), not on column 0 itself
//
// Frame i is the analysis window centred on sample 512·i, i.e. time i/30 s. A track of
// n samples at 15360 Hz has floor(n / 512) frames = floor(duration_s · 30): the same count
// as a 30 fps motion of that duration (librosa's centred count would be one more).

#include <Eigen/Core>
#include <array>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/common/error.hpp"
#include "core/music/audio.hpp"  // kSampleRate, load_music
#include "core/music/beats.hpp"

namespace dancerl::music {

inline constexpr int kFps = 30;
inline constexpr int kFeatureDim = 35;
inline constexpr int kMfccCount = 20;
inline constexpr int kColumnEnvelope = 0;
inline constexpr int kColumnMfcc = 1;     // .. kColumnMfcc + 19
inline constexpr int kColumnChroma = 21;  // .. kColumnChroma + 11, C first
inline constexpr int kColumnOnsetPeak = 33;
inline constexpr int kColumnBeat = 34;

using FeatureMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct MusicFeatures {
  FeatureMatrix values;                // (frames x 35), columns as above
  std::vector<double> beat_times_s;    // (beats) sub-frame beat times
  std::vector<int> onset_peak_frames;  // (peaks) frames where column 33 is 1
  double tempo_bpm = 0.0;
  int frames = 0;
};

// "envelope", "mfcc_0" .. "mfcc_19", "chroma_C" .. "chroma_B", "onset_peak", "beat".
const std::array<std::string_view, kFeatureDim>& feature_column_names();

// Features of mono samples at kSampleRate. Fails when there is less than one frame
// (512 samples) of audio.
Result<MusicFeatures> compute_features(std::span<const float> samples,
                                       const BeatTrackerConfig& beats = {});

// load_music(path) then compute_features: errors name the file.
Result<MusicFeatures> load_music_features(const std::string& path,
                                          const BeatTrackerConfig& beats = {});

}  // namespace dancerl::music
