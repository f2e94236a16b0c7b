// `dancerl score MOTION [--json] [--music WAV | --beats-from-music WAV]`: imitate a .motion
// on the humanoid and print both rewards (eq. 5 r_imit, eq. 6 r_anti; eq. 1 r_policy) and
// every per-motion metric of core/physics/score.hpp.

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "core/policy/policy_imitator.hpp"
#include "core/motion/motion_file.hpp"
#include "core/music/features.hpp"
#include "core/physics/score.hpp"
#include "storage/corpus/manifest.hpp"

namespace dancerl::cli {
namespace {

struct ScoreArgs {
  std::string motion, music, beats_music, out;
  bool json = false;
  int start = 0, frames = 0;  // frames 0: to the end
  double height_m = 1.70, physics_hz = 240, force_max_bw = 0.2, self_contact_margin_m = 0;
  bool physics_volumes = false, imitated_metrics = false;
  std::string imitator;  // a policy file; empty: the PD tracker
};

// Exact beats when the WAV is a track of a corpus (DIR/music/<id>.wav beside
// DIR/manifest.json); nullopt when it is not.
std::optional<std::vector<double>> corpus_beats(const std::string& wav) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path path = fs::weakly_canonical(wav, ec);
  if (ec) return std::nullopt;
  const fs::path dir = path.parent_path().parent_path();
  if (!fs::exists(dir / std::string(corpus::kManifestName), ec)) return std::nullopt;
  auto c = corpus::load_corpus(dir.string());
  if (!c) return std::nullopt;
  for (const auto& track : c->tracks)
    if (fs::weakly_canonical(c->track_path(track), ec) == path) return track.beat_times_s;
  return std::nullopt;
}

Result<std::vector<double>> beats_of(const ScoreArgs& args, std::string& source) {
  if (!args.music.empty()) {
    if (auto exact = corpus_beats(args.music)) {
      source = "corpus manifest";
      return *exact;
    }
  }
  const std::string& wav = args.music.empty() ? args.beats_music : args.music;
  auto features = music::load_music_features(wav);
  if (!features) return std::unexpected(features.error());
  source = "beat tracker";
  return features->beat_times_s;
}

int run_score(const ScoreArgs& args) {
  if (!args.music.empty() && !args.beats_music.empty())
    return report(Error{"give --music or --beats-from-music, not both"});
  auto clip = motion::read_motion(args.motion);
  if (!clip) return report(clip.error());
  motion::Motion reference = *clip;
  if (args.start < 0 || args.frames < 0) return report(Error{"--start and --frames must be >= 0"});
  if (args.start > 0 || args.frames > 0) {
    if (args.start >= clip->frames())
      return report(Error{args.motion + ": --start " + std::to_string(args.start) +
                          " is past the clip's " + std::to_string(clip->frames()) + " frames"});
    const int count = args.frames > 0 ? std::min(args.frames, clip->frames() - args.start)
                                      : clip->frames() - args.start;
    reference = motion::slice(*clip, args.start, count);
  }

  std::vector<double> beats;
  std::string beat_source;
  if (!args.music.empty() || !args.beats_music.empty()) {
    auto b = beats_of(args, beat_source);
    if (!b) return report(b.error());
    const double offset_s = args.start / reference.fps;  // the clip starts with the music
    for (double t : *b) beats.push_back(t - offset_s);
  }

  physics::ScoreConfig config;
  config.height_m = args.height_m;
  config.humanoid.timestep_s = 1.0 / args.physics_hz;
  config.imitator.residual_force_max_bw = args.force_max_bw;
  config.humanoid.self_contact_margin_m = args.self_contact_margin_m;
  config.imitated_metrics = args.imitated_metrics;
  if (args.physics_volumes) config.penetration_volumes = physics::PenetrationVolumes::kPhysics;
  physics::Scorer scorer(config);
  if (!args.imitator.empty()) {
    auto imitator = policy::PolicyImitator::load(args.imitator, motion::make_skeleton(args.height_m));
    if (!imitator) return report(imitator.error());
    scorer.set_imitator(std::move(*imitator));
  }
  auto score = scorer.score(reference, beats);
  if (!score) return report(Error{args.motion + ": " + score.error().message});
  if (!args.out.empty())
    if (auto s = motion::write_motion(args.out, score->imitated); !s) return report(s.error());

  if (args.json) {
    nlohmann::ordered_json j;
    j["motion"] = args.motion;
    j["frames"] = reference.frames();
    j["fps"] = reference.fps;
    j["r_imit"] = score->r_imit;
    j["r_anti"] = score->r_anti;
    j["r_policy"] = score->r_policy;
    j["failed"] = score->failed;
    j["first_failed_frame"] = score->first_failed_frame;
    j["failure"] = score->failure;
    nlohmann::ordered_json m = nlohmann::ordered_json::object();
    for (const auto& [name, value] : score->metrics) m[name] = value;
    j["metrics"] = m;
    j["beats"] = beats.size();
    if (!beat_source.empty()) j["beat_source"] = beat_source;
    j["physics_steps"] = score->physics_steps;
    j["imitate_seconds"] = score->imitate_seconds;
    j["metrics_seconds"] = score->metrics_seconds;
    std::printf("%s\n", j.dump().c_str());
    return 0;
  }
  std::printf("%s: %d frames, %.2f s\n", args.motion.c_str(), reference.frames(),
              reference.duration_s());
  std::printf("  %-26s %.4f   (eq. 5, max 1)\n", "r_imit", score->r_imit);
  std::printf("  %-26s %.4g   (eq. 6)\n", "r_anti", score->r_anti);
  std::printf("  %-26s %.4f   (eq. 1, max 1.1)\n", "r_policy", score->r_policy);
  if (score->failed)
    std::printf("  %-26s from frame %d (%s)\n", "failed", score->first_failed_frame,
                score->failure.c_str());
  else
    std::printf("  %-26s no\n", "failed");
  for (const auto& [name, value] : score->metrics)
    std::printf("  %-26s %.6g\n", name.c_str(), value);
  if (!beat_source.empty())
    std::printf("  (bas from %zu beats, %s)\n", beats.size(), beat_source.c_str());
  std::printf("  time: imitation + rewards %.1f ms, metrics %.1f ms (%ld physics steps)\n",
              1e3 * score->imitate_seconds, 1e3 * score->metrics_seconds, score->physics_steps);
  return 0;
}

}  // namespace

void add_score_commands(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "score",
      "Imitate a .motion on the simulated humanoid; print r_imit (eq. 5), r_anti (eq. 6), "
      "r_policy (eq. 1) and the per-motion metrics (penetration, PFC, BAS, magnitude, ...)");
  auto args = std::make_shared<ScoreArgs>();
  cmd->add_option("MOTION", args->motion, "a .motion file")->required()->check(readable_file());
  cmd->add_flag("--json", args->json, "print one JSON object");
  cmd->add_option("--music", args->music,
                  "the clip's music (for BAS): a corpus track's exact beats, else tracked")
      ->check(readable_file());
  cmd->add_option("--beats-from-music", args->beats_music,
                  "track the beats of this audio file (for BAS)");
  cmd->add_option("--start", args->start, "score from this frame (the music is shifted too)");
  cmd->add_option("--frames", args->frames, "score this many frames (0: to the end)");
  cmd->add_option("--out", args->out, "write the imitated motion to this .motion file");
  cmd->add_option("--imitator", args->imitator,
                  "a policy file (dancerl policy train) imitates instead of the PD tracker");
  cmd->add_option("--height", args->height_m, "body height (m)")
      ->check(cli::range(0.5, 2.5))
      ->capture_default_str();
  cmd->add_option("--hz", args->physics_hz, "physics rate (steps per second)")
      ->check(cli::range(60.0, 2000.0))
      ->capture_default_str();
  cmd->add_option("--fmax", args->force_max_bw, "residual force bound (x body weight)")
      ->check(cli::range(0.0, 10.0))
      ->capture_default_str();
  cmd->add_option("--self-contact-margin", args->self_contact_margin_m,
                  "experiment: body parts meet this far apart (m) in the simulation")
      ->check(cli::range(0.0, 0.1))
      ->capture_default_str();
  cmd->add_flag("--physics-volumes", args->physics_volumes,
                "count penetration on the humanoid's collision geoms, not the metric's");
  cmd->add_flag("--imitated-metrics", args->imitated_metrics,
                "also penetration and PFC of the imitated motion");
  on_run(cmd, [args] { return run_score(*args); });
}

}  // namespace dancerl::cli
