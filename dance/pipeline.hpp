#pragma once
// `dancerl dance SONG --out DIR`: a song to everything an animator needs, in one call —
//   DIR/dance.motion  the dance (30 fps), as `dancerl generate` writes it
//   DIR/dance.mp4     the dancer rendered with the song muxed in, penetrating parts red
//                     (as `dancerl render` draws them)
//   DIR/dance.glb     glTF 2.0 for Blender / game engines, DIR/dance.wav the song beside it
//                     (glTF has no standard audio; asset.extras.music names the file)
//   DIR/dance.bvh     BVH
//   DIR/summary.json  length, tempo, penetration, PFC, BAS, r_imit (the simulated humanoid's
//                     imitation, eq. 5) and where every file went
// The stages report their share of the work to a progress callback.

#include <cstdint>
#include <functional>
#include <string>

#include "core/common/error.hpp"
#include "dance/sample.hpp"

namespace dancerl::dance {

struct DanceOptions {
  std::string song;
  std::string model = "base";  // dance/model_choice.hpp
  std::string runs_dir = "runs";
  std::string out_dir;
  double seconds = 0;  // 0: the whole song
  SampleOptions sampling;
  int width = 640, height = 480;  // the video
};

struct DanceSummary {
  std::string song, model;
  double song_s = 0, dance_s = 0;
  int frames = 0;
  double tempo_bpm = 0;
  int beats = 0;
  double penetration_rate = 0, pfc = 0, fgd = 0, bas = 0, magnitude = 0;
  double r_imit = 0, r_anti = 0;
  bool failed = false;  // the humanoid fell while imitating
  bool video_has_music = false;
  std::string motion, video, glb, music, bvh, summary;  // the files written
  double seconds_taken = 0;
};

// fraction in [0, 1] of the whole job; stage says what runs now ("dancing: step 12/50").
using ProgressFn = std::function<void(double fraction, const std::string& stage)>;

// Everything is checked (song, model, the song's length) before the first file is written.
Result<DanceSummary> make_dance(const DanceOptions& options, const ProgressFn& progress = {});

// The summary as summary.json writes it.
std::string summary_json(const DanceSummary& summary);

}  // namespace dancerl::dance
