#pragma once
// A Slurm cluster of one node on this machine, for the tests of `dancerl launch slurm`: its
// own munged (key and socket in a temporary folder), slurmctld and slurmd with a slurm.conf
// of their own (this host as a node of 2 CPUs, ports and state folders of this process), so
// it never meets a system Slurm or another test's. Started once per test binary, stopped
// (every job cancelled, the daemons ended) when it exits. SLURM_CONF is set in this process,
// so sbatch, scontrol and `dancerl launch slurm` started by the tests use this cluster.

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <string>

namespace dancerl::testing {

// Polls `done` every 200 ms; false after `timeout`.
bool poll_until(const std::function<bool()>& done, std::chrono::milliseconds timeout);

class SlurmCluster {
 public:
  // The one cluster of this process, started on first use; ok() false and error() why when
  // it could not start.
  static SlurmCluster& get();
  // Why these tests cannot run here ("" when they can): not root, or Debian's slurm-wlm,
  // munge or fastdds-tools missing.
  static std::string skip_reason();

  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  const std::filesystem::path& dir() const { return dir_; }
  const std::string& partition() const { return partition_; }

  // `scontrol -o show job ID` as KEY -> VALUE (empty when Slurm no longer knows the job).
  std::map<std::string, std::string> job(const std::string& id) const;
  // Waits until the job's JobState is `state` (e.g. "COMPLETED"); false after `timeout`.
  bool wait_state(const std::string& id, const std::string& state,
                  std::chrono::seconds timeout) const;
  // How many jobs squeue lists (pending, running or completing).
  int queued_jobs() const;
  // The daemons' logs, for a failure's message.
  std::string logs() const;

  ~SlurmCluster();

 private:
  SlurmCluster();
  std::string start();
  std::filesystem::path dir_;
  std::string partition_ = "dltest";
  std::string error_;
  int munged_ = -1, slurmctld_ = -1, slurmd_ = -1;
};

}  // namespace dancerl::testing
