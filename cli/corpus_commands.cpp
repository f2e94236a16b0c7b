// `dancerl corpus make --out DIR`: synthesizes the embedded corpus (music, dances,
// labelled artifacts, manifest); `dancerl corpus info DIR`: what a corpus holds.

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/command.hpp"
#include "core/common/progress.hpp"
#include "synthesis/corpus.hpp"

namespace dancerl::cli {
namespace {

int run_make(const corpus::CorpusConfig& config, const std::string& out) {
  if (auto ok = corpus::check_config(config); !ok) return report(ok.error());
  const int files = config.tracks * (1 + config.dancers_per_track);
  Progress progress("corpus", static_cast<size_t>(files));
  const auto made = corpus::make_corpus(config, out, [&](int done, int, const std::string& item) {
    progress.update(static_cast<size_t>(done), item);
  });
  if (!made) return report(made.error());
  const corpus::CorpusSummary s = corpus::summarize(*made);
  progress.finish(std::to_string(s.tracks) + " tracks, " + std::to_string(s.clips) + " clips");
  std::printf(
      "%s: %d tracks (%.0f s of music), %d clips (%d frames), %d with artifacts; "
      "%d train / %d test windows; seed %llu, %.1f s\n",
      out.c_str(), s.tracks, s.music_s, s.clips, s.frames, s.clips_with_artifacts, s.train_windows,
      s.test_windows, static_cast<unsigned long long>(config.seed), progress.elapsed_s());
  return 0;
}

int run_info(const std::string& dir, bool json) {
  const auto loaded = corpus::load_corpus(dir);
  if (!loaded) return report(loaded.error());
  const corpus::CorpusSummary s = corpus::summarize(*loaded);
  const auto to_object = [](const std::vector<std::pair<std::string, int>>& counts) {
    nlohmann::ordered_json o = nlohmann::ordered_json::object();
    for (const auto& [name, n] : counts) o[name] = n;
    return o;
  };
  if (json) {
    nlohmann::ordered_json j;
    j["dir"] = dir;
    j["generator_version"] = loaded->generator_version;
    j["seed"] = loaded->seed;
    j["tracks"] = s.tracks;
    j["clips"] = s.clips;
    j["frames"] = s.frames;
    j["music_s"] = s.music_s;
    j["tracks_per_style"] = to_object(s.tracks_per_style);
    j["tracks_per_split"] = to_object(s.tracks_per_split);
    j["clips_per_split"] = to_object(s.clips_per_split);
    j["clips_with_artifacts"] = s.clips_with_artifacts;
    j["artifacts_per_type"] = to_object(s.artifacts_per_type);
    j["windows"] = {{"train", s.train_windows},
                    {"test", s.test_windows},
                    {"frames", loaded->window_frames},
                    {"stride_frames", loaded->window_stride_frames}};
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  const auto line = [](const char* title, const std::vector<std::pair<std::string, int>>& counts) {
    std::printf("%-20s", title);
    for (const auto& [name, n] : counts) std::printf(" %s %d", name.c_str(), n);
    std::printf("\n");
  };
  std::printf("%s: %s, seed %llu\n", dir.c_str(), loaded->generator_version.c_str(),
              static_cast<unsigned long long>(loaded->seed));
  std::printf("%-20s %d (%.0f s of music)\n", "tracks", s.tracks, s.music_s);
  std::printf("%-20s %d (%d frames, %.0f s)\n", "clips", s.clips, s.frames,
              s.frames / (loaded->clips.empty() ? 30.0 : loaded->clips.front().fps));
  line("tracks per style", s.tracks_per_style);
  line("tracks per split", s.tracks_per_split);
  line("clips per split", s.clips_per_split);
  std::printf("%-20s %d of %d\n", "clips w/ artifacts", s.clips_with_artifacts, s.clips);
  line("artifact events", s.artifacts_per_type);
  std::printf("%-20s train %d, test %d (%d frames, stride %d)\n", "windows", s.train_windows,
              s.test_windows, loaded->window_frames, loaded->window_stride_frames);
  return 0;
}

}  // namespace

void add_corpus_commands(CLI::App& app) {
  CLI::App* corpus_cmd = app.add_subcommand(
      "corpus", "The embedded dance corpus: synthesized music, dances and labelled artifacts");
  corpus_cmd->require_subcommand(1);

  auto config = std::make_shared<corpus::CorpusConfig>();
  auto out = std::make_shared<std::string>();
  CLI::App* make = corpus_cmd->add_subcommand(
      "make", "Synthesize the corpus (the same seed gives the same bytes)");
  make->add_option("--out", *out, "Folder to write (manifest.json, music/, motions/)")->required();
  make->add_option("--seed", config->seed, "Seed of everything random")->capture_default_str();
  make->add_option("--tracks", config->tracks, "Music tracks (styles in turn)")
      ->capture_default_str();
  make->add_option("--dancers", config->dancers_per_track, "Dancers per track")
      ->capture_default_str();
  make->add_option("--artifact-share", config->artifact_share,
                   "Share of clips made physically imperfect, labelled")
      ->capture_default_str();
  make->add_option("--sample-rate", config->sample_rate, "WAV sample rate, Hz")
      ->capture_default_str();
  on_run(make, [config, out] { return run_make(*config, *out); });

  auto dir = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  CLI::App* info = corpus_cmd->add_subcommand("info", "Counts per style, split and artifact");
  info->add_option("DIR", *dir, "Corpus folder")->required()->check(readable_dir());
  info->add_flag("--json", *json, "Print JSON");
  on_run(info, [dir, json] { return run_info(*dir, *json); });
}

}  // namespace dancerl::cli
