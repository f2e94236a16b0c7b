#pragma once
// `dancerl corpus make`: the embedded corpus, a small AIST++ made here, deterministically
// from one seed: music tracks in several styles with known beats, several dancers per
// track, a labelled share of physically imperfect clips, and a split by music track.

#include <cstdint>
#include <functional>
#include <string>

#include "core/common/error.hpp"
#include "core/motion/skeleton.hpp"
#include "synthesis/artifacts.hpp"
#include "synthesis/choreography.hpp"
#include "storage/corpus/manifest.hpp"

namespace dancerl::corpus {

struct CorpusConfig {
  uint64_t seed = 1;
  int tracks = 20;            // styles in turn: house, hiphop, funk, breakbeat, latin
  int dancers_per_track = 4;  // drawn from a pool of dancer_pool profiles
  int dancer_pool = 8;
  double artifact_share = 0.15;  // share of clips with artifacts
  int sample_rate = 22050;       // Hz, mono 16-bit WAV
  double fps = 30.0;
  int test_tracks_per_style = 1;  // the last tracks of each style (a style keeps >= 1 train)
};

// Checks the ranges (one-line error naming the setting).
Status check_config(const CorpusConfig& config);

// What decides one clip of the corpus `config` makes: clip `clip_index` is the track's
// index times dancers_per_track plus the dancer's place in the track's cast (the order of
// the manifest's clips).
struct ClipPlan {
  std::string id;  // track id + "_" + dancer id
  DanceRequest request;
  ArtifactPlan artifacts;  // no labels for a clean clip
};
Result<ClipPlan> plan_clip(const CorpusConfig& config, int clip_index);

// The clip's dance, as make_corpus writes it, or (with_artifacts = false) its clean twin:
// the same request without the skating windows and without the arm and floating events,
// keeping the same no-jump ranges. The arm and floating events change only their labels'
// frames; a skate leaves the body elsewhere, and since the choreographer picks moves from
// where the body stands, the twin may dance other moves after it (compare Dance::moves).
Dance synthesize_clip(const ClipPlan& plan, const motion::Skeleton& skeleton,
                      bool with_artifacts = true);

// Called after every written file: (files done, files in all, the file's name).
using CorpusProgress = std::function<void(int done, int total, const std::string& item)>;

// Writes the corpus to `dir` (created if missing; files of an earlier corpus there are
// overwritten) and returns its manifest. The same config gives the same bytes.
Result<Corpus> make_corpus(const CorpusConfig& config, const std::string& dir,
                           const CorpusProgress& progress = {});

}  // namespace dancerl::corpus
