#pragma once
// The evaluator's writer: a bounded queue of records between the DDS intake and the SQLite
// file, written by a thread of its own, so the intake keeps reading the topics while the
// file is locked (another process's transaction, a backup) or failing (a full disk).
//
// A record leaves the queue only once its transaction has committed: a failed write is
// retried with back-off (50 ms doubling to 2 s), never dropped, so a lock of any length
// costs nothing but time. A record the store refuses as malformed (not a SQLite failure) is
// dropped and counted. A full queue refuses new records, counts them as lost and says so:
// the archive is then incomplete and the evaluator's report says so. The counts count
// committed rows only.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "storage/metrics_store/store.hpp"

namespace dancerl::evaluator {

// One unit of work for the writer; exactly one of its parts is set (by `kind`).
struct ArchiveJob {
  enum class Kind { kSamples, kIteration, kEvaluation, kActors } kind = Kind::kSamples;
  std::vector<metrics_store::SampleRecord>
      samples;                                 // kSamples: live rows; kIteration: the accepted
  metrics_store::RunRecord run;                // kIteration: the run and its params
  metrics_store::IterationRecord iteration;    // kIteration
  bool settle = true;  // kIteration: the record lists its samples (else the rows stay as they are)
  metrics_store::EvaluationRecord evaluation;  // kEvaluation
  std::vector<metrics_store::ActorRecord>
      actors;  // kActors: the newest view (replaces an older one queued)
};

// What was committed, what waits, what was lost.
struct ArchiveCounts {
  // Committed: iterations with the samples they used, evaluations; `shown` counts the rows of
  // trajectories of the open version written before its iteration settled it.
  int64_t samples = 0, iterations = 0, evaluations = 0, shown = 0;
  int64_t queued = 0;         // jobs waiting (the one being retried included)
  int64_t lost = 0;           // jobs refused by a full queue
  int64_t refused = 0;        // jobs the store refused as malformed
  int64_t failures = 0;       // failed transactions (each retried)
  bool retrying = false;      // the front job's last write failed
  double retrying_for_s = 0;  // since when
  std::string last_error;     // of the last failed write
};

class ArchiveWriter {
 public:
  // Takes the store; `capacity` jobs at most wait (samples batches, iterations, evaluations).
  ArchiveWriter(metrics_store::MetricsStore store, size_t capacity);
  ~ArchiveWriter();  // stops the thread; what is still queued is not written (see drain)
  ArchiveWriter(const ArchiveWriter&) = delete;
  ArchiveWriter& operator=(const ArchiveWriter&) = delete;

  // Never blocks on the file: false (and the job counted lost, loudly) when the queue is full.
  bool push(ArchiveJob job);
  // Waits until every queued job is written, or `timeout` without a commit passes (the file
  // keeps failing): true when the queue is empty. A lock that ends in time is waited out:
  // the timeout restarts at every commit and while the failure is a lock (SQLITE_BUSY or
  // SQLITE_LOCKED), up to `lock_timeout`.
  bool drain(std::chrono::milliseconds timeout, std::chrono::milliseconds lock_timeout);
  ArchiveCounts counts() const;
  bool idle() const;  // nothing queued

 private:
  void run();
  bool write(const ArchiveJob& job, int64_t& rows);

  metrics_store::MetricsStore store_;
  size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, written_;
  std::deque<ArchiveJob> queue_;
  ArchiveCounts counts_;
  // (run, version) -> the samples its committed iteration used: a record delivered again (a
  // resumed learner republishing it, a redone version) counts once, with its newest samples.
  std::map<std::pair<std::string, int64_t>, int64_t> settled_;
  std::chrono::steady_clock::time_point failing_since_;
  std::chrono::steady_clock::time_point last_commit_;
  double next_report_s_ = 10;  // the next "still cannot write" line, seconds into a failure
  int last_code_ = 0;
  bool stopping_ = false;
  bool busy_ = false;  // the thread holds the front job
  std::thread thread_;
};

}  // namespace dancerl::evaluator
