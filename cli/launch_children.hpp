#pragma once
// What `dancerl launch local` does with the processes it starts, for either job (the
// fine-tuning job, cli/launch_commands.cpp; the policy job, cli/launch_policy_commands.cpp):
// spawning this binary as a role with its log, reaping, supervision (an actor that dies is
// reported, the evaluator is started again), the orderly stop at the end, and the check of
// the archive against the learner's iteration records.

#include <sys/types.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "idl/bus/bus.hpp"
#include "idl/rlPubSubTypes.h"
#include "storage/metrics_store/store.hpp"

namespace dancerl::cli {

struct Child {
  std::string role;
  pid_t pid = -1;
  std::string log;
  int status = 0;
  bool running = false;
  std::vector<std::string> args;  // to start it again
  int restarts = 0;
};

// `append`: the log goes on after what an earlier run of the role wrote (--resume).
Result<Child> spawn(const std::string& role, const std::vector<std::string>& args,
                    const std::string& log, bool append);
// True when `c` has ended (its status then set); `block`: wait for it.
bool reap(Child& c, bool block);
// The last `lines` lines of a file, indented.
std::string tail(const std::string& path, int lines);
std::string describe_exit(const Child& c);
// The held-out evaluation of the run's first archived version against its last.
void print_table(const metrics_store::MetricsStore& store, const std::string& run);
// What the archive lacks of what the learner reported (its iteration records: version ->
// samples used) and of the evaluations scheduled; "" when it holds all of it, once. `made`:
// the versions the learner must have made (a run that ended as planned), each of which needs
// a record in `learned`: without them, a launch that heard no record at all would find
// nothing missing.
std::string missing_from_archive(const metrics_store::MetricsStore& store, const std::string& run,
                                 const std::map<uint32_t, uint32_t>& learned,
                                 const std::set<int64_t>& evaluations,
                                 const std::set<int64_t>& made = {});

// Starts the roles of one launch, each this binary with its log in `dir`/<role>.log
// (appended to with `append`, for --resume) and `--secure DIR` when security is on.
struct RoleStarter {
  std::string dir;
  std::string secure_dir;  // empty: no DDS-Security
  bool append = false;
  std::vector<Child> children;
  // False (said) when it cannot be started.
  bool start(const std::string& role, std::vector<std::string> args);
};
// The evaluator's command line of a launch: archives `run` into `db`, evaluates every
// `eval_every` versions with `windows` held-out windows per test track, exits after `last`.
std::vector<std::string> evaluator_args(const std::string& db, const std::string& domain,
                                        const std::string& run, const std::string& corpus,
                                        int eval_every, int last, int windows);
// Waits (up to `seconds`, or until `stop`) until `iterations` is matched with a writer, the
// learner's just started, and says so when it is not: the actors start after it, so that
// no iteration record can be made before this launch hears them (a short run could
// otherwise end before the two processes discover each other, and its progress lines and
// the archive's check would miss it). False when not matched.
bool wait_for_learner(const bus::Reader<msg::IterationPubSubType>& iterations, double seconds,
                      const std::atomic<bool>& stop);
// "PREFIX-<date>-<time>": the run id of a launch without --run.
std::string stamped_run_id(const std::string& prefix);

// One look at the children, children.front() the evaluator: the evaluator keeps no state of
// its own (what it missed comes back with the learner's records), so one that dies is said
// at once and started again (5 times at most); true when another role but the learner died
// with a failure (said, with the end of its log). `stopping`: exits are expected.
bool supervise_children(std::vector<Child>& children, bool stopping);
// The run until the learner (children[1]) ends: every iteration record of `run` is noted in
// `learned` (version -> samples used) and shown by `show`; the children are supervised.
// Returns 0, or 1 when a role died (supervise_children) or the learner failed (said, with the
// end of its log). `stop` (Ctrl-C) ends the watch early.
int watch_run(std::vector<Child>& children, bus::Reader<msg::IterationPubSubType>& iterations,
              const std::string& run, std::map<uint32_t, uint32_t>& learned,
              const std::atomic<bool>& stop,
              const std::function<void(const msg::Iteration&)>& show);
// The end of a run: the actors go; the evaluator (children.front()) finishes its last
// evaluation and exits by itself (or is stopped when `stop` is set); every process gets 10 s
// after SIGTERM, then SIGKILL. Returns `code`, or 1 when it was 0 and the evaluator failed.
int finish_children(std::vector<Child>& children, int code, const std::atomic<bool>& stop);
// Opens `db` read-only, prints the evaluation table and checks it against the learner's
// records and the versions it must have made (missing_from_archive); false, said in one
// line, when it does not match.
bool archive_matches(const std::string& db, const std::string& run,
                     const std::map<uint32_t, uint32_t>& learned,
                     const std::set<int64_t>& scheduled, const std::set<int64_t>& made = {});

}  // namespace dancerl::cli
