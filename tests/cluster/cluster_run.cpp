#include "tests/cluster/cluster_run.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "storage/metrics_store/store.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl::testing {

namespace fs = std::filesystem;

const Assets& cluster_assets() {
  static const Assets assets = [] {
    Assets a;
    a.dir = fs::temp_directory_path() / ("dancerl_cluster_" + std::to_string(getpid()));
    fs::remove_all(a.dir);
    fs::create_directories(a.dir);
    a.corpus = a.dir / "corpus";
    a.model = a.dir / "tiny.ckpt";
    const auto corpus =
        run_dancerl("corpus make --out " + a.corpus.string() + " --tracks 10 --dancers 2");
    if (corpus.exit_code != 0) {
      a.error = "corpus make failed: " + corpus.output;
      return a;
    }
    const auto base =
        run_dancerl("pretrain --corpus " + a.corpus.string() + " --out " + a.model.string() +
                    " --preset tiny --steps 2 --warmup 1 --validation-windows 0 --threads 1");
    if (base.exit_code != 0) a.error = "pretrain failed: " + base.output;
    return a;
  }();
  // The shared files go when the test binary exits; a failed test's run folder (its logs)
  // stays, and with it the folder.
  static const struct Cleanup {
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(assets.corpus, ec);
      fs::remove(assets.model, ec);
      fs::remove(assets.dir, ec);
    }
  } cleanup;
  return assets;
}

ClusterRun::ClusterRun(Hosts& hosts, RunConfig config) : hosts_(hosts), config_(std::move(config)) {
  dir_ = cluster_assets().dir / config_.tag;
  fs::remove_all(dir_);
  fs::create_directories(dir_);
}

ClusterRun::~ClusterRun() {
  // Logs stay on failure for a look; the Assets folder goes with the process's temp files.
  if (!::testing::Test::HasFailure()) fs::remove_all(dir_);
}

std::string ClusterRun::log(const std::string& name) const {
  std::ifstream in(log_path(name));
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> ClusterRun::env_with(const std::vector<std::string>& env) const {
  std::vector<std::string> all;
  if (!config_.profiles.empty()) all.push_back("DANCERL_PROFILES=" + config_.profiles);
  all.insert(all.end(), env.begin(), env.end());
  return all;
}

pid_t ClusterRun::start_learner(int host, int iterations, bool resume,
                                const std::vector<std::string>& env) {
  const Assets& a = cluster_assets();
  std::vector<std::string> argv = {dancerl_exe(),
                                   "learner",
                                   "--run",
                                   config_.tag,
                                   "--corpus",
                                   a.corpus.string(),
                                   "--state",
                                   state(),
                                   "--samples-per-iter",
                                   std::to_string(config_.samples_per_iter),
                                   "--samples-per-track",
                                   std::to_string(config_.samples_per_track),
                                   "--ddim-steps",
                                   std::to_string(config_.ddim_steps),
                                   "--iterations",
                                   std::to_string(iterations),
                                   "--checkpoint-every",
                                   "1",
                                   "--threads",
                                   "1",
                                   "--domain",
                                   std::to_string(config_.domain)};
  if (resume)
    argv.push_back("--resume");
  else
    argv.insert(argv.end(), {"--base", a.model.string()});
  return hosts_.start(host, argv, log_path("learner"), env_with(env));
}

pid_t ClusterRun::start_evaluator(int host, const std::vector<std::string>& env) {
  const Assets& a = cluster_assets();
  return hosts_.start(
      host,
      {dancerl_exe(), "evaluator", "--db", db(), "--run", config_.tag, "--corpus",
       a.corpus.string(), "--eval-every", "0", "--domain", std::to_string(config_.domain)},
      log_path("evaluator"), env_with(env));
}

pid_t ClusterRun::start_actor(int host, const std::string& name,
                              const std::vector<std::string>& env) {
  return hosts_.start(host,
                      {dancerl_exe(), "actor", "--run", config_.tag, "--threads", "1", "--verbose",
                       "--domain", std::to_string(config_.domain)},
                      log_path(name), env_with(env));
}

std::vector<metrics_store::IterationRecord> ClusterRun::iterations() const {
  if (!fs::exists(db())) return {};
  auto store = metrics_store::MetricsStore::open(db(), {.read_only = true});
  if (!store) return {};
  auto rows = store->iterations(config_.tag);
  return rows ? *rows : std::vector<metrics_store::IterationRecord>{};
}

std::vector<metrics_store::SampleRecord> ClusterRun::samples() const {
  if (!fs::exists(db())) return {};
  auto store = metrics_store::MetricsStore::open(db(), {.read_only = true});
  if (!store) return {};
  auto rows = store->samples(config_.tag);
  return rows ? *rows : std::vector<metrics_store::SampleRecord>{};
}

namespace {
// Runs `sql` and returns the rows, each row's columns joined by '|'.
std::vector<std::string> query(const std::string& path, const std::string& sql) {
  std::vector<std::string> rows;
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    sqlite3_close(db);
    return {"cannot open " + path};
  }
  sqlite3_busy_timeout(db, 5000);
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) {
    rows.push_back(std::string("bad query: ") + sqlite3_errmsg(db));
  } else {
    while (sqlite3_step(st) == SQLITE_ROW) {
      std::string row;
      for (int i = 0; i < sqlite3_column_count(st); ++i) {
        const unsigned char* text = sqlite3_column_text(st, i);
        row += (i ? "|" : "") + std::string(text ? reinterpret_cast<const char*>(text) : "NULL");
      }
      rows.push_back(row);
    }
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return rows;
}
}  // namespace

std::string ClusterRun::integrity_check() const {
  std::string out;
  for (const std::string& row : query(db(), "PRAGMA integrity_check"))
    out += (out.empty() ? "" : "; ") + row;
  return out;
}

int ClusterRun::duplicate_rows() const {
  int n = 0;
  for (const char* sql :
       {"SELECT run_id, version, task_id, actor_id FROM samples GROUP BY 1, 2, 3, 4 HAVING "
        "count(*) > 1",
        "SELECT sample_id FROM samples GROUP BY 1 HAVING count(*) > 1",
        "SELECT run_id, version FROM iterations GROUP BY 1, 2 HAVING count(*) > 1",
        "SELECT run_id, version, reason FROM dropped GROUP BY 1, 2, 3 HAVING count(*) > 1",
        "SELECT run_id, source, key, version FROM metrics GROUP BY 1, 2, 3, 4 HAVING count(*) > 1"})
    n += static_cast<int>(query(db(), sql).size());
  return n;
}

bool ClusterRun::wait_for(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return true;
}

bool ClusterRun::wait_log(const std::string& name, const std::string& text,
                          std::chrono::milliseconds timeout) const {
  return wait_for([&] { return log(name).find(text) != std::string::npos; }, timeout);
}

::testing::AssertionResult ClusterRun::archived_iterations(size_t n,
                                                          std::chrono::milliseconds timeout) const {
  if (wait_for([&] { return iterations().size() >= n; }, timeout)) return ::testing::AssertionSuccess();
  std::string versions;
  for (const auto& it : iterations()) versions += " v" + std::to_string(it.version);
  return ::testing::AssertionFailure() << "the evaluator archived " << iterations().size() << " of " << n
                                       << " iterations (" << (versions.empty() ? " none" : versions)
                                       << " ); its log:\n"
                                       << log("evaluator") << "\nthe learner's log:\n"
                                       << log("learner");
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace dancerl::testing
