#pragma once
// A metrics database as a short run leaves it, written through MetricsStore (the
// evaluator's own writer): iterations 0..iterations-1 with the learner's metrics, 4 samples
// a version with per-sample metrics, evaluations every 5 versions and at the last, and the
// processes. Values follow known formulas so that tests can check what the page draws.

#include <string>

#include "core/common/error.hpp"

namespace dancerl::dashboard::testing {

// mean_r_imit at version v: 0.5 + 0.01 v; eval penetration_rate: 0.2 - 0.005 v.
Status fill_run(const std::string& db, const std::string& run, int iterations);

}  // namespace dancerl::dashboard::testing
