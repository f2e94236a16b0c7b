#pragma once
// Beat tracking on an onset envelope (features.cpp passes beat_novelty()): global tempo from the
// envelope's autocorrelation (a comb over the first four multiples of the beat period, times a
// log-Gaussian tempo prior), then Ellis's dynamic programming (D. P. W. Ellis, "Beat Tracking by
// Dynamic Programming", J. New Music Research 36(1), 2007; as in librosa.beat.beat_track), then
// each beat moved to the nearest envelope peak within a few frames, with a sub-frame
// (parabolic) position. aubio's beat positions are not used (docs/method.md: they are wrong).

#include <span>
#include <vector>

namespace dancerl::music {

struct BeatTrackerConfig {
  double fps = 30.0;      // envelope frames per second
  double min_bpm = 60.0;  // tempo search range
  double max_bpm = 200.0;
  // Prior on the tempo: exp(−½·(log2(bpm / prior_bpm) / prior_octaves)²). It decides
  // between tempi the envelope supports about equally, an octave apart typically. With
  // librosa's width of 1 octave, 67 BPM loses to 134 only by a factor 1.4, and breakbeats
  // (kick↔kick and snare↔snare repeat every 2 beats) went to half tempo: 7 of 100 corpus
  // tracks failed. 0.7 octave: 0 octave errors on those 100 and on 200 synthetic tracks of
  // 80–140 BPM; 0.5 octave doubled 80 BPM tracks with loud hi-hats (7 of 200).
  double prior_bpm = 120.0;
  double prior_octaves = 0.7;
  // Ellis's α: the cost of an inter-beat interval d against the period p is
  // α·log(d/p)²; librosa's default (and EDGE's setting) is 100.
  double tightness = 100.0;
  int refine_radius_frames = 2;       // a beat moves to the nearest peak within ± this
  double envelope_start_frame = 0.0;  // the frame (time · fps) of envelope[0]
};

struct BeatTrack {
  double tempo_bpm = 0.0;            // 60 / least-squares beat period (0 when no tempo)
  double estimated_bpm = 0.0;        // the global estimate that drove the DP
  std::vector<double> beat_times_s;  // (beats) increasing, ≥ 0; frame i is at time i / fps
  std::vector<int> beat_frames;      // (beats) the nearest frame ≥ 0 of each beat
};

// The global tempo in BPM from the envelope alone (0 when the envelope is flat or shorter
// than two periods of min_bpm).
double estimate_tempo(std::span<const float> envelope, const BeatTrackerConfig& config = {});

// Tempo and beats of an onset envelope (frames), e.g. onset_envelope() at 30 fps.
BeatTrack track_beats(std::span<const float> envelope, const BeatTrackerConfig& config = {});

// The beats inside frames [start_frame, start_frame + frames) at `fps`, in seconds from the
// window's start (what the scorer's BAS takes for a window of a track).
std::vector<double> beats_in_window(std::span<const double> beat_times_s, long start_frame,
                                    long frames, double fps = 30.0);

}  // namespace dancerl::music
