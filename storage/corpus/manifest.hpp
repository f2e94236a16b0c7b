#pragma once
// The corpus on disk and in memory. Layout of a corpus folder DIR:
//   DIR/manifest.json          tracks, clips, split, seed, generator version
//   DIR/music/<track>.wav      mono 16-bit PCM
//   DIR/motions/<clip>.motion  core/motion/motion_file.hpp
// load_corpus() is what the diffusion, physics and RL code use; its errors name the file
// and the field that was wrong.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/common/error.hpp"

namespace dancerl::corpus {

inline constexpr std::string_view kGeneratorVersion = "dancerl-corpus 2";
inline constexpr std::string_view kManifestName = "manifest.json";

// Artifact types.
inline constexpr std::string_view kArmThroughBody = "arm_through_body";  // hand inside torso/head
inline constexpr std::string_view kFootSkate = "foot_skate";  // weight-bearing feet glide
inline constexpr std::string_view kFloating = "floating";     // both feet off, no jump

enum class Split { kTrain, kTest };
std::string_view split_name(Split split);

struct ArtifactLabel {
  std::string type;    // one of the k* names above
  std::string part;    // "left_arm" / "right_arm", "feet", "body"
  std::string target;  // arm_through_body: "torso" or "head"; empty otherwise
  int start_frame = 0;
  int end_frame = 0;     // exclusive
  double magnitude = 0;  // floating: lift (m); foot_skate: peak speed (m/s); arm: 1
};

struct TrackInfo {
  std::string id;
  std::string file;  // relative to the corpus folder
  std::string style;
  double bpm = 0;
  double duration_s = 0;
  std::string key;  // "A minor"
  int sample_rate = 0;
  int beats_per_bar = 4;
  double first_beat_s = 0;
  std::vector<double> beat_times_s;
  Split split = Split::kTrain;
};

struct MoveSegment {
  std::string name;
  int start_frame = 0;
  int end_frame = 0;
  bool mirrored = false;
};

struct ClipInfo {
  std::string id;
  std::string track;
  std::string dancer;
  std::string file;  // relative to the corpus folder
  int frames = 0;
  double fps = 30;
  std::vector<ArtifactLabel> artifacts;  // empty: a clean clip
  std::vector<MoveSegment> moves;
};

struct Corpus {
  std::string dir;  // where it was loaded from (not stored)
  std::string generator_version;
  uint64_t seed = 0;
  double artifact_share = 0;
  int window_frames = 150;
  int window_stride_frames = 15;
  std::vector<TrackInfo> tracks;
  std::vector<ClipInfo> clips;

  const TrackInfo* find_track(std::string_view id) const;  // nullptr when unknown
  std::string track_path(const TrackInfo& track) const;    // dir / file
  std::string clip_path(const ClipInfo& clip) const;
  std::vector<std::string> split_tracks(Split split) const;
};

// Writes DIR/manifest.json (atomically) from the corpus; the file's bytes depend only on
// the corpus's content.
Status write_manifest(const Corpus& corpus, const std::string& dir);
// Reads and checks DIR/manifest.json, and that every referenced file exists.
Result<Corpus> load_corpus(const std::string& dir);

// Training samples: windows of `window_frames` at `stride_frames` over the clips of the
// split's tracks, each (clip index in corpus.clips, first frame).
struct Window {
  int clip = 0;
  int start_frame = 0;
};
struct WindowOptions {
  int window_frames = 150;  // 5 s at 30 fps
  int stride_frames = 15;   // 0.5 s
  bool include_artifact_clips = true;
};
std::vector<Window> windows(const Corpus& corpus, Split split, const WindowOptions& options = {});

// Counts for `dancerl corpus info`.
struct CorpusSummary {
  int tracks = 0, clips = 0, frames = 0;
  double music_s = 0;
  std::vector<std::pair<std::string, int>> tracks_per_style;  // sorted by style name
  std::vector<std::pair<std::string, int>> tracks_per_split;
  std::vector<std::pair<std::string, int>> clips_per_split;
  std::vector<std::pair<std::string, int>> artifacts_per_type;  // label counts
  int clips_with_artifacts = 0;
  int train_windows = 0, test_windows = 0;
};
CorpusSummary summarize(const Corpus& corpus);

}  // namespace dancerl::corpus
