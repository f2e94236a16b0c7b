#include "tests/slurm/slurm_jobs.hpp"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <set>

#include "storage/metrics_store/store.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/text_file.hpp"

namespace dancerl::testing {

namespace fs = std::filesystem;

const Assets& assets(const SlurmCluster&) {
  static const Assets a = [] {
    const std::string prefix = "dancerl_slurm_assets_";
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(fs::temp_directory_path(), ec)) {
      const std::string name = e.path().filename().string();
      const pid_t owner = name.rfind(prefix, 0) == 0 ? std::atoi(name.c_str() + prefix.size()) : 0;
      if (owner > 0 && kill(owner, 0) != 0 && errno == ESRCH) fs::remove_all(e.path(), ec);
    }
    const fs::path dir = fs::temp_directory_path() / (prefix + std::to_string(getppid()));
    Assets made{dir / "corpus", dir / "tiny.ckpt", ""};
    if (fs::exists(dir / "ready")) return made;
    const fs::path making = dir.string() + ".making." + std::to_string(getpid());
    fs::create_directories(making);
    const auto corpus = run_dancerl("corpus make --out " + (making / "corpus").string() +
                                    " --tracks 6 --dancers 2");
    if (corpus.exit_code != 0) made.error = "corpus make: " + corpus.output;
    const auto base =
        run_dancerl("pretrain --corpus " + (making / "corpus").string() + " --out " +
                    (making / "tiny.ckpt").string() +
                    " --preset tiny --steps 2 --warmup 1 --validation-windows 0 --threads 1");
    if (made.error.empty() && base.exit_code != 0) made.error = "pretrain: " + base.output;
    std::ofstream(making / "ready") << "made by " << getpid() << "\n";
    if (made.error.empty()) fs::rename(making, dir, ec);
    if (ec || !made.error.empty()) fs::remove_all(making, ec);
    if (made.error.empty() && !fs::exists(dir / "ready"))
      made.error = "cannot make " + dir.string();
    return made;
  }();
  return a;
}
const Assets& placeholder_assets(const SlurmCluster& cluster) {
  static const Assets a = [&] {
    Assets made{cluster.dir() / "empty_corpus", cluster.dir() / "empty.ckpt", ""};
    fs::create_directories(made.corpus);
    std::ofstream(made.model).put('\0');
    return made;
  }();
  return a;
}

std::string launch_args(const SlurmCluster& cluster, const Assets& a, const std::string& run,
                        const std::map<std::string, std::string>& change) {
  std::map<std::string, std::string> o = {{"--partition", cluster.partition()},
                                          {"--nodes", "1"},
                                          {"--actors-per-node", "2"},
                                          {"--time", "10"},
                                          {"--run", run},
                                          {"--workdir", cluster.dir().string()},
                                          {"--base", a.model.string()},
                                          {"--corpus", a.corpus.string()},
                                          {"--iterations", std::to_string(kIterations)},
                                          {"--samples-per-iter", std::to_string(kSamplesPerIter)},
                                          {"--samples-per-track", "2"},
                                          {"--ddim-steps", "4"},
                                          {"--learner-threads", "1"},
                                          {"--eval-every", "0"},
                                          {"--eval-windows", "1"},
                                          {"--domain", std::to_string(kDomain)},
                                          {"--iteration-seconds", "20"},
                                          {"--warning", "30"}};
  for (const auto& [key, value] : change) o[key] = value;
  std::string args = "launch slurm";
  for (const auto& [key, value] : o)
    if (!value.empty()) args += " " + key + " " + value;
  return args;
}

std::string job_id(const std::string& output) {
  const std::string tag = "submitted job ";
  const size_t at = output.find(tag);
  if (at == std::string::npos) return "";
  const size_t end = output.find(':', at);
  return output.substr(at + tag.size(), end - at - tag.size());
}

std::string sqlite(const fs::path& db, const std::string& sql) {
  const auto r = run_shell("sqlite3 -readonly '" + db.string() + "' \"" + sql + "\" 2>&1");
  std::string out = r.output;
  while (!out.empty() && out.back() == '\n') out.pop_back();
  return out;
}

void expect_complete_run(const fs::path& db, const std::string& run, int per_iter, int versions) {
  auto store = metrics_store::MetricsStore::open(db.string(), {.read_only = true});
  ASSERT_TRUE(store) << store.error().message;
  const auto iterations = store->iterations(run);
  ASSERT_TRUE(iterations);
  ASSERT_EQ(iterations->size(), static_cast<size_t>(versions));
  for (int v = 0; v < versions; ++v) {
    const auto& it = (*iterations)[static_cast<size_t>(v)];
    EXPECT_EQ(it.version, v);
    EXPECT_EQ(it.samples, per_iter) << "version " << v << ": the learner's count";
    if (v > 0) {
      EXPECT_GT(it.finished_unix_s, (*iterations)[static_cast<size_t>(v - 1)].finished_unix_s);
    }
  }
  const auto samples = store->samples(run);
  ASSERT_TRUE(samples);
  std::map<int64_t, std::set<int64_t>> tasks;
  std::set<std::string> actors;
  for (const auto& s : *samples) {
    tasks[s.version].insert(s.task_id);
    actors.insert(s.actor_id);
  }
  for (int v = 0; v < versions; ++v)
    EXPECT_EQ(tasks[v].size(), static_cast<size_t>(per_iter)) << "distinct tasks of version " << v;
  EXPECT_GE(actors.size(), 2u) << "actors that delivered samples";
  EXPECT_EQ(sqlite(db, "PRAGMA integrity_check"), "ok");
  EXPECT_EQ(sqlite(db,
                   "SELECT count(*) FROM (SELECT 1 FROM iterations GROUP BY run_id, version HAVING "
                   "count(*) > 1)"),
            "0");
  EXPECT_EQ(
      sqlite(
          db,
          "SELECT count(*) FROM (SELECT 1 FROM samples GROUP BY run_id, version, task_id, actor_id "
          "HAVING count(*) > 1)"),
      "0");
}

::testing::AssertionResult completed(const SlurmCluster& cluster, const std::string& id,
                                     const fs::path& dir, std::chrono::seconds timeout) {
  if (cluster.wait_state(id, "COMPLETED", timeout)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "job " << id << " is " << cluster.job(id)["JobState"] << "; slurm-" << id << ".out:\n"
         << read_text(dir / ("slurm-" + id + ".out")) << "\nlearner.log:\n"
         << read_text(dir / "learner.log") << "\nevaluator.log:\n"
         << read_text(dir / "evaluator.log") << "\nactor-0.log:\n"
         << read_text(dir / "actor-0.log");
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace dancerl::testing
