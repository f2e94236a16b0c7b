#pragma once
// The reference clips a tracking policy learns from and is evaluated on. Header only and
// free of MuJoCo, so the corpus loader (storage/corpus/references.hpp) can fill it.

#include <string>
#include <vector>

#include "core/motion/motion.hpp"

namespace dancerl::policy {

// The reference clips a policy learns to track (a corpus split's clean clips), all at the
// same frame rate and on one skeleton.
struct ReferenceSet {
  std::vector<std::string> ids;
  std::vector<motion::Motion> clips;
  double height_m = 1.70;  // the skeleton's standing height

  size_t size() const { return clips.size(); }
};

}  // namespace dancerl::policy
