#pragma once
// The clips a motion-tracking policy learns from and is evaluated on: a split's clips as
// policy::ReferenceSet (ids and motions, on the corpus's 1.70 m skeleton).

#include "core/common/error.hpp"
#include "core/policy/references.hpp"
#include "storage/corpus/manifest.hpp"

namespace dancerl::corpus {

// Every clip of the split's tracks (only the clean ones with clean_only), in manifest order;
// fails naming the file on an unreadable clip, or when the split has none.
Result<policy::ReferenceSet> load_references(const Corpus& corpus, Split split,
                                             bool clean_only = true);

}  // namespace dancerl::corpus
