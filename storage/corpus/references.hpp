#pragma once
// The clips a motion-tracking policy learns from and is evaluated on: a split's clips as
// motions, with their ids.

#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/motion/motion.hpp"
#include "storage/corpus/manifest.hpp"

namespace dancerl::corpus {

struct NamedMotion {
  std::string id;
  motion::Motion motion;
};

// Every clip of the split's tracks (only the clean ones with clean_only), in manifest order;
// fails naming the file on an unreadable clip, or when the split has none.
Result<std::vector<NamedMotion>> load_clip_motions(const Corpus& corpus, Split split,
                                                   bool clean_only = true);

}  // namespace dancerl::corpus
