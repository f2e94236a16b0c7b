#pragma once
// A corpus split loaded for learning: every track's 35-d music features and every clip's
// 151-d EDGE frames, frame-aligned (30 fps both), and the 5 s windows over them. This is
// what pre-training, the RL catalog and the evaluation statistics read.

#include <functional>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/motion/normalizer.hpp"
#include "core/music/features.hpp"
#include "storage/corpus/manifest.hpp"

namespace dancerl::corpus {

struct TrackData {
  int track = 0;                  // index in corpus.tracks
  music::FeatureMatrix features;  // (frames x 35)
};

struct ClipData {
  int clip = 0;                // index in corpus.clips
  int track = 0;               // index into Dataset::tracks
  motion::RowMatrixXd frames;  // (frames x 151) EDGE frames, as many as the music has
  bool clean = true;           // no labelled artifact
};

struct DatasetWindow {
  int clip = 0;  // index into Dataset::clips
  int start_frame = 0;
};

struct Dataset {
  Split split = Split::kTrain;
  std::vector<TrackData> tracks;
  std::vector<ClipData> clips;
  std::vector<DatasetWindow> windows;  // window_frames long, at the corpus's stride
  int window_frames = 150;
};

// Called once per file read: (files done, files in all, the file's name).
using DatasetProgress = std::function<void(int done, int total, const std::string& item)>;

// Loads the split's tracks and clips (the 1.70 m skeleton of the corpus for the contact
// labels). A clip and its music may differ by a frame or two (decoding rounds); both are cut
// to the shorter. Fails, naming the file, on unreadable music or motion, or a split with no
// window.
Result<Dataset> load_dataset(const Corpus& corpus, Split split, const WindowOptions& options = {},
                             const DatasetProgress& progress = {});

// Per-channel min/max over every frame of every clip (the motion normalizer EDGE fits on
// its training set) and over every music frame (the music normalizer).
Result<motion::MinMaxNormalizer> fit_motion_normalizer(const Dataset& dataset);
Result<motion::MinMaxNormalizer> fit_music_normalizer(const Dataset& dataset);

}  // namespace dancerl::corpus
