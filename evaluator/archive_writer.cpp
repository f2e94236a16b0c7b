#include "evaluator/archive_writer.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <cstdio>
#include <optional>
#include <span>

namespace dancerl::evaluator {

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

bool is_lock(int code) {
  return code == SQLITE_BUSY || code == SQLITE_LOCKED;
}

const char* kind_name(ArchiveJob::Kind kind) {
  switch (kind) {
    case ArchiveJob::Kind::kSamples:
      return "a batch of samples";
    case ArchiveJob::Kind::kIteration:
      return "an iteration record";
    case ArchiveJob::Kind::kEvaluation:
      return "an evaluation";
    case ArchiveJob::Kind::kActors:
      return "the processes seen";
  }
  return "a record";
}

}  // namespace

ArchiveWriter::ArchiveWriter(metrics_store::MetricsStore store, size_t capacity)
    : store_(std::move(store)),
      capacity_(std::max<size_t>(1, capacity)),
      last_commit_(Clock::now()) {
  thread_ = std::thread([this] { run(); });
}

ArchiveWriter::~ArchiveWriter() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool ArchiveWriter::push(ArchiveJob job) {
  std::unique_lock lock(mutex_);
  if (job.kind == ArchiveJob::Kind::kActors) {
    // The newest view of the processes replaces an older one still waiting (not the one
    // being written, at the front).
    for (size_t i = busy_ ? 1 : 0; i < queue_.size(); ++i)
      if (queue_[i].kind == ArchiveJob::Kind::kActors) {
        queue_[i] = std::move(job);
        return true;
      }
  }
  if (queue_.size() >= capacity_) {
    ++counts_.lost;
    std::fprintf(stderr,
                 "dancerl evaluator: ARCHIVE INCOMPLETE: the write queue is full (%zu records "
                 "waiting for %s); "
                 "%s was not archived (%lld lost so far)\n",
                 queue_.size(), store_.path().c_str(), kind_name(job.kind),
                 static_cast<long long>(counts_.lost));
    return false;
  }
  queue_.push_back(std::move(job));
  counts_.queued = static_cast<int64_t>(queue_.size());
  lock.unlock();
  wake_.notify_all();
  return true;
}

bool ArchiveWriter::write(const ArchiveJob& job, int64_t& rows) {
  Status s;
  switch (job.kind) {
    case ArchiveJob::Kind::kSamples:
      s = store_.append(job.samples);
      rows = static_cast<int64_t>(job.samples.size());
      break;
    case ArchiveJob::Kind::kIteration:
      s = store_.put_iteration(
          job.run, job.iteration,
          job.settle ? std::optional<std::span<const metrics_store::SampleRecord>>(job.samples)
                     : std::nullopt);
      rows = 1;
      break;
    case ArchiveJob::Kind::kEvaluation:
      s = store_.put(job.evaluation);
      rows = 1;
      break;
    case ArchiveJob::Kind::kActors:
      for (const metrics_store::ActorRecord& a : job.actors)
        if (s) s = store_.upsert(a);
      rows = 0;
      break;
  }
  if (s) return true;
  std::lock_guard lock(mutex_);
  counts_.last_error = s.error().message;
  last_code_ = store_.last_failure();
  return false;
}

void ArchiveWriter::run() {
  auto backoff = std::chrono::milliseconds(50);
  while (true) {
    std::unique_lock lock(mutex_);
    wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
    if (stopping_) return;
    busy_ = true;
    const ArchiveJob& job = queue_.front();  // only this thread removes jobs: the reference holds
    lock.unlock();
    int64_t rows = 0;
    const bool ok = write(job, rows);
    lock.lock();
    busy_ = false;
    if (ok) {
      if (counts_.retrying)
        std::fprintf(
            stderr,
            "dancerl evaluator: %s written again after %.1f s of failures; %zu records waiting\n",
            store_.path().c_str(), seconds(Clock::now() - failing_since_), queue_.size() - 1);
      counts_.retrying = false;
      counts_.retrying_for_s = 0;
      switch (job.kind) {
        case ArchiveJob::Kind::kSamples:
          counts_.shown += rows;
          break;
        case ArchiveJob::Kind::kIteration: {
          const int64_t used = static_cast<int64_t>(job.samples.size());
          const auto [entry, fresh] =
              settled_.try_emplace({job.iteration.run_id, job.iteration.version}, 0);
          if (fresh) counts_.iterations += 1;
          counts_.samples += used - entry->second;
          entry->second = used;
          break;
        }
        case ArchiveJob::Kind::kEvaluation:
          counts_.evaluations += 1;
          break;
        case ArchiveJob::Kind::kActors:
          break;
      }
      queue_.pop_front();
      counts_.queued = static_cast<int64_t>(queue_.size());
      last_commit_ = Clock::now();
      backoff = std::chrono::milliseconds(50);
      lock.unlock();
      written_.notify_all();
      continue;
    }
    ++counts_.failures;
    if (last_code_ == SQLITE_OK) {
      // Not a failure of the file: the store refused the record itself, and always will.
      ++counts_.refused;
      std::fprintf(stderr, "dancerl evaluator: ARCHIVE INCOMPLETE: %s refused: %s\n",
                   kind_name(job.kind), counts_.last_error.c_str());
      queue_.pop_front();
      counts_.queued = static_cast<int64_t>(queue_.size());
      lock.unlock();
      written_.notify_all();
      continue;
    }
    const auto now = Clock::now();
    if (!counts_.retrying) {
      counts_.retrying = true;
      failing_since_ = now;
      next_report_s_ = 10;
      std::fprintf(stderr, "dancerl evaluator: cannot write %s: %s; %zu records held, retrying\n",
                   kind_name(job.kind), counts_.last_error.c_str(), queue_.size());
    } else if (seconds(now - failing_since_) >= next_report_s_) {
      next_report_s_ += 10;
      std::fprintf(stderr,
                   "dancerl evaluator: still cannot write after %.0f s (%s); %zu records held\n",
                   seconds(now - failing_since_), counts_.last_error.c_str(), queue_.size());
    }
    counts_.retrying_for_s = seconds(now - failing_since_);
    wake_.wait_for(lock, backoff, [&] { return stopping_; });
    backoff = std::min<std::chrono::milliseconds>(2 * backoff, std::chrono::seconds(2));
  }
}

bool ArchiveWriter::drain(std::chrono::milliseconds timeout,
                          std::chrono::milliseconds lock_timeout) {
  std::unique_lock lock(mutex_);
  const auto start = Clock::now();
  while (!queue_.empty()) {
    const auto now = Clock::now();
    const bool locked = counts_.retrying && is_lock(last_code_);
    if (locked ? now - start > lock_timeout : now - std::max(last_commit_, start) > timeout)
      return false;
    written_.wait_for(lock, std::chrono::milliseconds(100));
  }
  return true;
}

ArchiveCounts ArchiveWriter::counts() const {
  std::lock_guard lock(mutex_);
  return counts_;
}

bool ArchiveWriter::idle() const {
  std::lock_guard lock(mutex_);
  return queue_.empty();
}

}  // namespace dancerl::evaluator
