#pragma once
// The onset-strength envelope and its peaks, after librosa.onset.onset_strength and
// librosa.onset.onset_detect (librosa 0.10), at 30 frames per second.

#include <span>
#include <vector>

#include "core/music/spectrum.hpp"

namespace dancerl::music {

// In place: power → decibels, 10·log10(max(1e-10, p)), then floored at (max − top_db) with
// the maximum over the whole matrix (librosa.power_to_db, ref = 1, amin = 1e-10).
void power_to_db(RowMatrixF& power, float top_db = 80.0f);

// Latency compensation. A centred 2048-sample Hann window reaches 1024 samples (2 frames)
// ahead, but its tail is near zero: an onset 512 samples right of a frame's centre already
// has weight 0.5, so the dB flux jumps one frame before the onset. librosa (center=True)
// shifts the envelope by n_fft / (2·hop) = 2 frames, which puts a click's peak one frame
// late; shifting by 1 puts it on the click's own frame (tests/music/features_test.cpp).
inline constexpr int kOnsetShiftFrames = 1;
// Frames before frame 0 that onset_envelope needs: one for the difference plus the shift.
inline constexpr int kOnsetLeadFrames = 1 + kOnsetShiftFrames;

// env[i] = mean over mel bands b of max(0, S[i − s][b] − S[i − s − 1][b]), s = shift
// (0 .. kOnsetShiftFrames), S the dB mel spectrogram. mel_db: (kOnsetLeadFrames + frames
// x 128), row r is frame r − kOnsetLeadFrames. Returns (frames).
std::vector<float> onset_envelope(const RowMatrixF& mel_db, int frames,
                                  int shift = kOnsetShiftFrames);

// The novelty the beat tracker runs on: the same flux, of log(1 + γ·P/P_max) instead of
// decibels (P the mel power, P_max its maximum over the track, γ = 100). The 80 dB range of
// the dB flux makes a quiet hi-hat jump as far as a kick, so on tracks with loud 16th-note
// hats the envelope's strongest period is not the beat; the compression keeps loud events
// loud. Measured on 200 synthetic tracks (80–140 BPM, 8 drum patterns) with the tempo
// estimator of beats.cpp: 0 wrong tempi for γ = 30..3000, 3 for 10⁴, 19 for the dB flux.
// Its rise is more gradual than the dB flux's (a half-weighted onset is a quarter of the
// power, not −6 dB), so it peaks on the onset's own frame unshifted (measured on the drum
// tracks of tests/music/beats_test.cpp: mean |error| 33 ms shifted by 1, ~5 ms unshifted).
// An onset at t = 0 rises partly in frame −1 already, so the novelty starts there.
inline constexpr float kBeatNoveltyGamma = 100.0f;
// mel_power: (kOnsetLeadFrames + frames x 128), as for onset_envelope. Returns
// (frames + 1): element j is frame j − 1, unshifted.
std::vector<float> beat_novelty(const RowMatrixF& mel_power, int frames);

// librosa.util.peak_pick on the envelope normalized to [0, 1] (minus min, over max):
// frame n is a peak when it is the maximum of [n − pre_max, n + post_max], at least
// delta above the mean of [n − pre_avg, n + post_avg], and more than `wait` frames after
// the previous peak. librosa's defaults in seconds (0.03, 0, 0.1, 0.1, 0.03) round to 0
// frames at 30 fps, which makes every frame its own local maximum; one frame is the least
// that means "a peak", so the maximum windows are 1 frame each side.
struct PeakPickConfig {
  int pre_max = 1;
  int post_max = 1;
  int pre_avg = 3;   // 0.1 s
  int post_avg = 3;  // 0.1 s
  float delta = 0.07f;
  int wait = 1;
};
std::vector<int> pick_onset_peaks(std::span<const float> envelope,
                                  const PeakPickConfig& config = {});

}  // namespace dancerl::music
