#pragma once
// Shared by the learner tests: a small corpus made once per test binary (5 tracks, one
// dancer each: every track is in the training split) and a temporary folder per process.

#include <unistd.h>

#include <filesystem>
#include <string>

#include "synthesis/corpus.hpp"

namespace dancerl::learner::testing {

namespace fs = std::filesystem;

inline fs::path temp_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("dancerl_learner_" + name + "_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir;
}

// The corpus folder, made on first use (a few seconds) and removed at exit; empty on
// failure.
struct TempCorpus {
  std::string dir;
  ~TempCorpus() {
    if (!dir.empty()) fs::remove_all(dir);
  }
};

inline const std::string& small_corpus() {
  static const TempCorpus corpus{[] {
    const fs::path path = temp_dir("corpus");
    corpus::CorpusConfig config;
    config.tracks = 5;
    config.dancers_per_track = 1;
    config.dancer_pool = 2;
    config.sample_rate = 15360;
    auto made = corpus::make_corpus(config, path.string());
    return made.has_value() ? path.string() : std::string();
  }()};
  return corpus.dir;
}

}  // namespace dancerl::learner::testing
