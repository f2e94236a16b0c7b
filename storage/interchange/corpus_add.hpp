#pragma once
// `dancerl corpus add`: an imported clip (a .motion, or a .bvh imported on the way) and
// its music into a corpus folder, through storage/corpus/manifest.hpp (load_corpus /
// write_manifest), so that the windows of the training code see it like any other clip.
// A missing DIR/manifest.json starts a new corpus of imported clips.
//
// The music is decoded and stored as DIR/music/<id>.wav (mono 16-bit PCM at the file's
// rate, like the synthesized tracks); its tempo and beats come from core/music's tracker;
// the clip is written as DIR/motions/<id>.motion at 30 fps; the manifest is written last
// (atomically), so a failure leaves the previous manifest in force.
//
// The manifest's clips each name a track, so a clip needs its music: without one the
// call fails (a clip-without-music entry needs a manifest change by its owner).

#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/motion/motion.hpp"
#include "storage/corpus/manifest.hpp"

namespace dancerl::interchange {

struct AddClipOptions {
  std::string clip_id;    // [A-Za-z0-9_-]+, unique among the corpus's clips and tracks
  std::string music_wav;  // required (see above)
  std::string dancer = "imported";
  std::string style = "imported";
  corpus::Split split = corpus::Split::kTrain;
};

struct AddedClip {
  std::string clip_id;
  std::string clip_file;   // relative to the corpus folder
  std::string track_file;  // relative to the corpus folder
  int frames = 0;
  double music_s = 0;
  double tempo_bpm = 0;
  int beats = 0;
  int windows = 0;  // training windows of this clip at the corpus's window settings
  bool new_corpus = false;
  std::vector<std::string> warnings;
};

Result<AddedClip> add_clip_to_corpus(const std::string& corpus_dir, const motion::Motion& motion,
                                     const AddClipOptions& options);

}  // namespace dancerl::interchange
