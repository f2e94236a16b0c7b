#pragma once
// Short-time spectra of the analysis signal, as librosa computes them for EDGE's features
// (librosa 0.10 defaults): centred frames (frame j is centred on sample j·hop, zeros
// outside the signal), periodic Hann window of n_fft = 2048, |STFT|² power, a 128-band
// Slaney mel filterbank (librosa.filters.mel, norm="slaney") and librosa's chroma
// filterbank (librosa.filters.chroma: Gaussian bumps per pitch class, octave weighting
// centred on 880 Hz with a width of 2 octaves, rows starting at C).

#include <Eigen/Core>
#include <span>
#include <vector>

namespace dancerl::music {

inline constexpr int kFftSize = 2048;   // 133 ms at 15360 Hz
inline constexpr int kHopLength = 512;  // 15360 / 512 = 30 frames per second
inline constexpr int kFftBins = kFftSize / 2 + 1;
inline constexpr int kMelBands = 128;
inline constexpr int kChromaBins = 12;  // C, C#, D, D#, E, F, F#, G, G#, A, A#, B

using RowMatrixF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Slaney's mel scale (librosa htk=False): linear below 1 kHz, logarithmic above.
double hz_to_mel(double hz);
double mel_to_hz(double mel);

struct SpectralFilters {
  std::vector<float> window;  // (n_fft) periodic Hann: 0.5 − 0.5·cos(2πt/n_fft)
  RowMatrixF mel;             // (128 x 1025) triangular, each row scaled by 2/(f_hi − f_lo)
  std::vector<int> mel_first_bin, mel_last_bin;  // (128) non-zero range of each row
  RowMatrixF chroma;                             // (12 x 1025)
};

// The filters for kSampleRate, built once; read-only and shared across threads.
const SpectralFilters& spectral_filters();

// Mel-band power and raw pitch-class energy of frames first_frame .. first_frame+count−1
// of `samples` (at kSampleRate). first_frame may be negative: those frames see zeros
// before the signal, which the onset envelope needs to catch an onset at t = 0.
struct FrameSpectra {
  int first_frame = 0;
  RowMatrixF mel_power;      // (count x 128)
  RowMatrixF chroma_energy;  // (count x 12), chroma filterbank · |STFT|²
};
FrameSpectra analyze_frames(std::span<const float> samples, int first_frame, int count);

}  // namespace dancerl::music
