#include "core/common/progress.hpp"

#include <unistd.h>

namespace dancerl {

Progress::Progress(std::string label, size_t total, double interval_s)
    : label_(std::move(label)),
      total_(total),
      interval_s_(interval_s),
      tty_(::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::update(size_t done, const std::string& detail) {
  done_ = done;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_print_).count();
  if (since < (tty_ ? 0.2 : interval_s_)) return;
  last_print_ = now;
  print(done, detail, false);
}

void Progress::finish(const std::string& detail) { print(total_, detail, true); }

void Progress::stop(const std::string& detail) { print(done_, detail, true); }

void Progress::print(size_t done, const std::string& detail, bool final) {
  const double t = elapsed_s();
  const double rate = t > 0 ? static_cast<double>(done) / t : 0.0;
  const double eta = rate > 0 && total_ > done ? static_cast<double>(total_ - done) / rate : 0.0;
  std::fprintf(stderr, "%s%s %zu/%zu (%.1f%%) %.2f/s %s %.0fs%s%s%s", tty_ ? "\r\033[K" : "",
               label_.c_str(), done, total_,
               total_ ? 100.0 * static_cast<double>(done) / static_cast<double>(total_) : 100.0,
               rate, final ? "elapsed" : "ETA", final ? t : eta, detail.empty() ? "" : "  ",
               detail.c_str(), (final || !tty_) ? "\n" : "");
  std::fflush(stderr);
}

}  // namespace dancerl
