#include "dance/model_choice.hpp"

#include <algorithm>
#include <filesystem>

namespace dancerl::dance {
namespace {

namespace fs = std::filesystem;

bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

// Runs with a learner state in `runs_dir`, sorted.
std::vector<std::string> runs_with_state(const std::string& runs_dir) {
  std::vector<std::string> runs;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(runs_dir, ec))
    if (is_file(entry.path() / "learner.state")) runs.push_back(entry.path().filename().string());
  std::sort(runs.begin(), runs.end());
  return runs;
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

}  // namespace

std::vector<std::string> base_model_candidates() {
  std::vector<std::string> out{kBaseModel};
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    out.push_back((exe.parent_path() / kBaseModel).string());
    out.push_back((exe.parent_path().parent_path() / kBaseModel).string());
  }
  return out;
}

Result<ModelChoice> choose_model(const std::string& spec, const std::string& runs_dir) {
  if (spec.empty()) return fail("--model: empty (base, a run name or a model file)");
  if (spec == "base") {
    const auto candidates = base_model_candidates();
    for (const std::string& path : candidates)
      if (is_file(path)) return ModelChoice{path, "base model " + path};
    return fail("--model base: " + std::string(kBaseModel) + " not found (looked in " +
                join(candidates) + ")");
  }
  if (is_file(spec)) return ModelChoice{spec, "model file " + spec};
  std::error_code ec;
  if (fs::is_directory(spec, ec)) return fail_file(spec, "is a directory, not a model file");
  const fs::path state = fs::path(runs_dir) / spec / "learner.state";
  if (is_file(state))
    return ModelChoice{state.string(), "run " + spec + " (" + state.string() + ")"};
  const auto runs = runs_with_state(runs_dir);
  return fail("--model " + spec + ": no such model file and no run '" + spec + "' (no " +
              state.string() + "; runs with a learner state in " + runs_dir +
              "/: " + (runs.empty() ? "none" : join(runs)) + ")");
}

}  // namespace dancerl::dance
