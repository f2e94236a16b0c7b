#include "storage/corpus/dataset.hpp"

#include <algorithm>
#include <map>

#include "core/motion/edge_frame.hpp"
#include "core/motion/motion_file.hpp"
#include "core/motion/skeleton.hpp"

namespace dancerl::corpus {

Result<Dataset> load_dataset(const Corpus& corpus, Split split, const WindowOptions& options,
                             const DatasetProgress& progress) {
  Dataset data;
  data.split = split;
  data.window_frames = options.window_frames;
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);

  std::vector<int> track_indices;
  for (int t = 0; t < static_cast<int>(corpus.tracks.size()); ++t)
    if (corpus.tracks[static_cast<size_t>(t)].split == split) track_indices.push_back(t);
  std::vector<int> clip_indices;
  for (int c = 0; c < static_cast<int>(corpus.clips.size()); ++c) {
    const ClipInfo& clip = corpus.clips[static_cast<size_t>(c)];
    const TrackInfo* track = corpus.find_track(clip.track);
    if (track != nullptr && track->split == split &&
        (options.include_artifact_clips || clip.artifacts.empty()))
      clip_indices.push_back(c);
  }
  const int total = static_cast<int>(track_indices.size() + clip_indices.size());
  int done = 0;

  std::map<std::string, int> track_of_id;  // track id -> index into data.tracks
  for (const int t : track_indices) {
    const TrackInfo& info = corpus.tracks[static_cast<size_t>(t)];
    auto features = music::load_music_features(corpus.track_path(info));
    if (!features) return std::unexpected(features.error());
    track_of_id[info.id] = static_cast<int>(data.tracks.size());
    data.tracks.push_back({.track = t, .features = std::move(features->values)});
    if (progress) progress(++done, total, info.file);
  }
  for (const int c : clip_indices) {
    const ClipInfo& info = corpus.clips[static_cast<size_t>(c)];
    const std::string path = corpus.clip_path(info);
    auto motion = motion::read_motion(path);
    if (!motion) return std::unexpected(motion.error());
    const int track = track_of_id.at(info.track);
    motion::RowMatrixXd frames = motion::encode(*motion, skeleton);
    const auto music_frames = data.tracks[static_cast<size_t>(track)].features.rows();
    const Eigen::Index n = std::min<Eigen::Index>(frames.rows(), music_frames);
    if (std::abs(frames.rows() - music_frames) > 3)
      return fail_file(path, std::to_string(frames.rows()) + " frames, but its music has " +
                                 std::to_string(music_frames));
    frames.conservativeResize(n, Eigen::NoChange);
    data.clips.push_back({.clip = c, .track = track, .frames = std::move(frames),
                          .clean = info.artifacts.empty()});
    if (progress) progress(++done, total, info.file);
  }
  for (int i = 0; i < static_cast<int>(data.clips.size()); ++i) {
    const auto frames = static_cast<int>(data.clips[static_cast<size_t>(i)].frames.rows());
    for (int start = 0; start + options.window_frames <= frames; start += options.stride_frames)
      data.windows.push_back({.clip = i, .start_frame = start});
  }
  if (data.windows.empty())
    return fail_file(corpus.dir, "the " + std::string(split_name(split)) + " split has no " +
                                     std::to_string(options.window_frames) + "-frame window");
  return data;
}

Result<motion::MinMaxNormalizer> fit_motion_normalizer(const Dataset& dataset) {
  std::vector<motion::RowMatrixXd> clips;
  clips.reserve(dataset.clips.size());
  for (const ClipData& clip : dataset.clips) clips.push_back(clip.frames);
  return motion::MinMaxNormalizer::fit(clips);
}

Result<motion::MinMaxNormalizer> fit_music_normalizer(const Dataset& dataset) {
  std::vector<motion::RowMatrixXd> tracks;
  tracks.reserve(dataset.tracks.size());
  for (const TrackData& track : dataset.tracks) tracks.push_back(track.features.cast<double>());
  return motion::MinMaxNormalizer::fit(tracks);
}

}  // namespace dancerl::corpus
