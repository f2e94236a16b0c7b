#include "dance/pipeline.hpp"

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/common/binary_io.hpp"
#include "core/metrics/penetration.hpp"
#include "core/motion/motion_file.hpp"
#include "core/physics/score.hpp"
#include "core/render/video.hpp"
#include "dance/model_choice.hpp"
#include "learner/rl_state.hpp"
#include "storage/interchange/export.hpp"

namespace dancerl::dance {
namespace {

namespace fs = std::filesystem;

// Shares of the whole job, from timing a 6 s song on 2 threads: sampling dominates.
constexpr double kFeaturesShare = 0.05, kSampleShare = 0.60, kScoreShare = 0.15, kVideoShare = 0.15;

double metric(const physics::Score& score, const std::string& name) {
  for (const auto& [key, value] : score.metrics)
    if (key == name) return value;
  return 0;
}

// The video: the dance with its penetrating parts red, the song muxed in.
Result<render::VideoReport> write_video(const DanceOptions& options, const motion::Motion& dance,
                                        const std::string& path) {
  render::RenderOptions render_options;
  render_options.width = options.width;
  render_options.height = options.height;
  if (auto ok = render::check_size(options.width, options.height); !ok)
    return std::unexpected(ok.error());
  const motion::Skeleton skeleton = motion::make_skeleton();
  render::BodyTrack track = render::make_track(dance, skeleton, render_options.fps);
  auto parts = metrics::penetration(dance, skeleton);
  if (!parts) return std::unexpected(parts.error());
  track.highlighted_parts = std::move(parts->parts_per_frame);
  render::VideoOptions video;
  video.music_path = options.song;
  auto written = render::write_video(std::span<const render::BodyTrack>(&track, 1), render_options,
                                     path, video);
  if (!written) return written;
  if (!written->music_muxed) return fail_file(path, "the video has no music: " + written->warning);
  return written;
}

}  // namespace

std::string summary_json(const DanceSummary& s) {
  nlohmann::ordered_json j;
  j["song"] = s.song;
  j["model"] = s.model;
  j["song_s"] = s.song_s;
  j["dance_s"] = s.dance_s;
  j["frames"] = s.frames;
  j["fps"] = music::kFps;
  j["tempo_bpm"] = s.tempo_bpm;
  j["beats"] = s.beats;
  j["penetration_rate"] = s.penetration_rate;
  j["pfc"] = s.pfc;
  j["fgd"] = s.fgd;
  j["bas"] = s.bas;
  j["magnitude"] = s.magnitude;
  j["r_imit"] = s.r_imit;
  j["r_anti"] = s.r_anti;
  j["failed"] = s.failed;
  j["files"] = {{"motion", s.motion}, {"video", s.video}, {"glb", s.glb},
                {"music", s.music},   {"bvh", s.bvh},     {"summary", s.summary}};
  j["seconds_taken"] = s.seconds_taken;
  return j.dump(2) + "\n";
}

Result<DanceSummary> make_dance(const DanceOptions& options, const ProgressFn& progress) {
  const auto start = std::chrono::steady_clock::now();
  const auto report = [&](double fraction, const std::string& stage) {
    if (progress) progress(fraction, stage);
  };
  if (options.out_dir.empty()) return fail("--out: a folder to write the dance into");
  if (options.seconds < 0) return fail("--seconds must be positive");
  const auto choice = choose_model(options.model, options.runs_dir);
  if (!choice) return std::unexpected(choice.error());
  if (auto ok = music::check_audio(options.song); !ok) return std::unexpected(ok.error());

  report(0, "music features and beats");
  const auto features = music::load_music_features(options.song);
  if (!features) return std::unexpected(features.error());
  const auto model = learner::load_model(choice->path);
  if (!model) return std::unexpected(model.error());
  const auto frames = dance_frames(options.song, *features, options.seconds, *model);
  if (!frames) return std::unexpected(frames.error());

  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  if (ec) return fail_file(options.out_dir, "cannot create the folder: " + ec.message());
  const auto file = [&](const char* name) { return (fs::path(options.out_dir) / name).string(); };
  DanceSummary s;
  s.song = options.song;
  s.model = choice->description;
  s.song_s = features->frames / static_cast<double>(music::kFps);
  s.tempo_bpm = features->tempo_bpm;
  s.beats = static_cast<int>(features->beat_times_s.size());

  report(kFeaturesShare, "dancing");
  const auto dance =
      sample_dance(*model, *features, *frames, options.sampling, [&](int done, int total) {
        report(kFeaturesShare + kSampleShare * done / total,
               "dancing: DDIM step " + std::to_string(done) + "/" + std::to_string(total));
      });
  if (!dance) return std::unexpected(dance.error());
  s.frames = dance->frames();
  s.dance_s = dance->frames() / static_cast<double>(music::kFps);
  s.motion = file("dance.motion");
  if (auto ok = motion::write_motion(s.motion, *dance); !ok) return std::unexpected(ok.error());

  report(kFeaturesShare + kSampleShare, "imitating it in MuJoCo");
  physics::ScoreConfig config;
  config.features = false;  // Div / FID are metrics of sets, not of one dance
  physics::Scorer scorer(config);
  const auto score = scorer.score(*dance, features->beat_times_s);
  if (!score) return fail_file(s.motion, score.error().message);
  s.r_imit = score->r_imit;
  s.r_anti = score->r_anti;
  s.failed = score->failed;
  s.penetration_rate = metric(*score, "penetration_rate");
  s.pfc = metric(*score, "pfc");
  s.fgd = metric(*score, "fgd");
  s.bas = metric(*score, "bas");
  s.magnitude = metric(*score, "magnitude");

  report(kFeaturesShare + kSampleShare + kScoreShare, "rendering the video");
  s.video = file("dance.mp4");
  const auto video = write_video(options, *dance, s.video);
  if (!video) return std::unexpected(video.error());
  s.video_has_music = video->music_muxed;

  report(kFeaturesShare + kSampleShare + kScoreShare + kVideoShare, "glTF and BVH");
  s.glb = file("dance.glb");
  const auto glb = interchange::export_motion(*dance, s.glb, {.music_wav = options.song});
  if (!glb) return std::unexpected(glb.error());
  s.music = glb->music_copy;
  s.bvh = file("dance.bvh");
  if (auto bvh = interchange::export_motion(*dance, s.bvh); !bvh)
    return std::unexpected(bvh.error());

  s.summary = file("summary.json");
  s.seconds_taken = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string json = summary_json(s);
  if (auto ok = write_file_atomic(s.summary, std::as_bytes(std::span(json.data(), json.size())));
      !ok)
    return std::unexpected(ok.error());
  report(1, "done");
  return s;
}

}  // namespace dancerl::dance
