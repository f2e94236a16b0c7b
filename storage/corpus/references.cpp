#include "storage/corpus/references.hpp"

#include <algorithm>

#include "core/motion/motion_file.hpp"

namespace dancerl::corpus {

Result<policy::ReferenceSet> load_references(const Corpus& corpus, Split split, bool clean_only) {
  const std::vector<std::string> tracks = corpus.split_tracks(split);
  policy::ReferenceSet out;
  for (const ClipInfo& clip : corpus.clips) {
    if (std::find(tracks.begin(), tracks.end(), clip.track) == tracks.end()) continue;
    if (clean_only && !clip.artifacts.empty()) continue;
    auto m = motion::read_motion(corpus.clip_path(clip));
    if (!m) return std::unexpected(m.error());
    out.ids.push_back(clip.id);
    out.clips.push_back(std::move(*m));
  }
  if (out.size() == 0)
    return fail(corpus.dir + ": no " + std::string(clean_only ? "clean " : "") + "clip in the " +
                std::string(split_name(split)) + " split");
  return out;
}

}  // namespace dancerl::corpus
