#pragma once
// A progress line for long work, redrawn in place on a terminal and printed every
// `interval` seconds otherwise (logs stay readable).

#include <chrono>
#include <cstdio>
#include <string>

namespace dancerl {

class Progress {
 public:
  Progress(std::string label, size_t total, double interval_s = 1.0);
  // Reports that `done` of total units are finished; `detail` is appended (e.g. "loss 0.12").
  void update(size_t done, const std::string& detail = {});
  // Prints the final line (with total elapsed time).
  void finish(const std::string& detail = {});
  // Prints the final line of work stopped before its total: at the last count reported.
  void stop(const std::string& detail = {});
  double elapsed_s() const;

 private:
  void print(size_t done, const std::string& detail, bool final);
  std::string label_;
  size_t total_;
  size_t done_ = 0;  // the last count reported
  double interval_s_;
  bool tty_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_print_;
};

}  // namespace dancerl
