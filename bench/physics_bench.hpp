#pragma once
// What the modes of bench/physics_bench share (physics_bench.cpp: the usage, the knobs and
// main; physics_bench_corpus.cpp: corpus and twins; physics_bench_study.cpp: study).

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/motion/motion.hpp"
#include "core/motion/skeleton.hpp"
#include "core/physics/imitator.hpp"
#include "core/physics/score.hpp"
#include "storage/corpus/manifest.hpp"

namespace dancerl::bench {

using namespace dancerl;

double thread_cpu_s();
double mean(const std::vector<double>& v);
// P(a random clean score > a random artifact score), ties count half.
double auc(const std::vector<double>& clean, const std::vector<double>& artifact);

// --imitator FILE: a learned policy (dancerl policy train) imitates in every mode instead of
// the PD tracker; empty: the tracker.
extern std::string g_imitator;

// The scoring configuration with the DANCERL_* knobs of the tracker applied.
physics::ScoreConfig bench_config();
// The --imitator policy with the DANCERL_P* knobs applied.
Result<std::shared_ptr<const physics::Imitator>> load_imitator(const motion::Skeleton& skeleton);
// Puts the --imitator policy into `scorer`; false (with the reason printed) if it fails.
bool use_imitator(physics::Scorer& scorer);

// Every 5 s window of the corpus's clips at `stride`: clean clips' windows (label null) and
// artifact clips' windows overlapping a label (the last one overlapping); false with the
// message printed when a clip cannot be read or `visit` returns false.
bool for_each_window(
    const corpus::Corpus& c, int stride,
    const std::function<bool(const corpus::ClipInfo& clip, int start, const motion::Motion& window,
                             const corpus::ArtifactLabel* label)>& visit);

int run_corpus(const corpus::Corpus& c, int stride);
int run_twins(const corpus::Corpus& c);
// Window statistics of the corpus (eq. 5's terms, body distance, self-contact, residual,
// aggregations over frames) and their AUCs; `dump` (if not empty) gets every window's frames.
int run_study(const corpus::Corpus& c, int stride, const std::string& dump);

}  // namespace dancerl::bench
