#include "synthesis/corpus.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>

#include "core/motion/motion_file.hpp"
#include "core/motion/skeleton.hpp"
#include "core/music/audio.hpp"
#include "synthesis/artifacts.hpp"
#include "synthesis/choreography.hpp"
#include "synthesis/music_synth.hpp"
#include "synthesis/rng.hpp"

namespace dancerl::corpus {
namespace {

// Which artifact events each clip gets: `share` of the clips, drawn by the corpus seed,
// the types taken in turn so that each appears; a third of them get a second event.
std::vector<std::vector<std::string_view>> assign_artifacts(const CorpusConfig& config, int clips) {
  std::vector<std::vector<std::string_view>> events(static_cast<size_t>(clips));
  Rng rng = Rng::derive(config.seed, "artifacts");
  std::vector<int> order(static_cast<size_t>(clips));
  std::iota(order.begin(), order.end(), 0);
  rng.shuffle(std::span<int>(order));
  const int imperfect =
      std::min(clips, static_cast<int>(std::lround(config.artifact_share * clips)));
  constexpr std::array<std::string_view, 3> types = {kArmThroughBody, kFootSkate, kFloating};
  for (int k = 0; k < imperfect; ++k) {
    auto& e = events[static_cast<size_t>(order[static_cast<size_t>(k)])];
    e.push_back(types[static_cast<size_t>(k % 3)]);
    if (rng.chance(0.33)) e.push_back(types[static_cast<size_t>(rng.uniform_int(0, 2))]);
  }
  return events;
}

// The track's cast: dancers_per_track distinct dancers of the pool, in pool order.
std::vector<int> track_cast(const CorpusConfig& config, int track) {
  std::vector<int> cast(static_cast<size_t>(config.dancer_pool));
  std::iota(cast.begin(), cast.end(), 0);
  Rng cast_rng = Rng::derive(config.seed, "cast", static_cast<uint64_t>(track));
  cast_rng.shuffle(std::span<int>(cast));
  cast.resize(static_cast<size_t>(config.dancers_per_track));
  std::sort(cast.begin(), cast.end());
  return cast;
}

ClipPlan make_clip_plan(const CorpusConfig& config, const TrackSpec& spec,
                        const DancerProfile& dancer, size_t clip_index,
                        std::span<const std::string_view> events) {
  ClipPlan plan;
  plan.id = spec.id + "_" + dancer.id;
  DanceRequest& request = plan.request;
  request.track = spec;
  request.dancer = dancer;
  request.seed = Rng::derive(config.seed, "clip", clip_index).next();
  request.fps = config.fps;
  const int frames = static_cast<int>(std::floor(spec.duration_s * config.fps));
  Rng artifact_rng = Rng::derive(config.seed, "artifact-place", clip_index);
  plan.artifacts = plan_artifacts(events, frames, config.fps, artifact_rng);
  request.no_flight = plan.artifacts.no_flight;
  request.skate = plan.artifacts.skate;
  return plan;
}

}  // namespace

Result<ClipPlan> plan_clip(const CorpusConfig& config, int clip_index) {
  if (auto ok = check_config(config); !ok) return std::unexpected(ok.error());
  const int clips_total = config.tracks * config.dancers_per_track;
  if (clip_index < 0 || clip_index >= clips_total)
    return fail("clip index " + std::to_string(clip_index) + " out of range: the corpus has " +
                std::to_string(clips_total) + " clips");
  const int t = clip_index / config.dancers_per_track;
  const int k = clip_index % config.dancers_per_track;
  const TrackSpec spec =
      make_track_spec(config.seed, t, kStyles[static_cast<size_t>(t % kNumStyles)]);
  const int d = track_cast(config, t)[static_cast<size_t>(k)];
  const auto events = assign_artifacts(config, clips_total);
  return make_clip_plan(config, spec, make_dancer(config.seed, d),
                        static_cast<size_t>(clip_index), events[static_cast<size_t>(clip_index)]);
}

Dance synthesize_clip(const ClipPlan& plan, const motion::Skeleton& skeleton,
                      bool with_artifacts) {
  DanceRequest request = plan.request;
  if (!with_artifacts) request.skate.clear();
  Dance dance = synthesize_dance(request, skeleton);
  if (with_artifacts) apply_artifacts(dance, plan.artifacts, skeleton);
  return dance;
}

Status check_config(const CorpusConfig& config) {
  if (config.tracks < 1 || config.tracks > 1000) return fail("--tracks must be in [1, 1000]");
  if (config.dancer_pool < 1 || config.dancer_pool > 100)
    return fail("dancer pool must be in [1, 100]");
  if (config.dancers_per_track < 1 || config.dancers_per_track > config.dancer_pool)
    return fail("--dancers must be in [1, " + std::to_string(config.dancer_pool) + "]");
  if (!(config.artifact_share >= 0.0 && config.artifact_share <= 1.0))
    return fail("--artifact-share must be in [0, 1]");
  if (config.sample_rate < 8000 || config.sample_rate > 96000)
    return fail("--sample-rate must be in [8000, 96000]");
  if (!(config.fps >= 10.0 && config.fps <= 240.0)) return fail("fps must be in [10, 240]");
  if (config.test_tracks_per_style < 0) return fail("test tracks per style must be >= 0");
  return {};
}

Result<Corpus> make_corpus(const CorpusConfig& config, const std::string& dir,
                           const CorpusProgress& progress) {
  if (auto ok = check_config(config); !ok) return std::unexpected(ok.error());
  std::error_code ec;
  for (const char* sub : {"music", "motions"}) {
    std::filesystem::create_directories(std::filesystem::path(dir) / sub, ec);
    if (ec)
      return fail_file((std::filesystem::path(dir) / sub).string(),
                       "cannot create: " + ec.message());
  }
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  std::vector<DancerProfile> pool;
  for (int d = 0; d < config.dancer_pool; ++d) pool.push_back(make_dancer(config.seed, d));

  // Tracks, and the split: per style, its last test_tracks_per_style tracks are test.
  std::vector<TrackSpec> specs;
  for (int t = 0; t < config.tracks; ++t)
    specs.push_back(make_track_spec(config.seed, t, kStyles[static_cast<size_t>(t % kNumStyles)]));
  std::vector<Split> splits(specs.size(), Split::kTrain);
  for (const Style style : kStyles) {
    std::vector<size_t> of_style;
    for (size_t t = 0; t < specs.size(); ++t)
      if (specs[t].style == style) of_style.push_back(t);
    const size_t tests =
        std::min<size_t>(config.test_tracks_per_style, of_style.empty() ? 0 : of_style.size() - 1);
    for (size_t k = 0; k < tests; ++k) splits[of_style[of_style.size() - 1 - k]] = Split::kTest;
  }

  const int clips_total = config.tracks * config.dancers_per_track;
  const auto events = assign_artifacts(config, clips_total);
  const int files_total = config.tracks + clips_total;
  int files_done = 0;

  Corpus corpus;
  corpus.dir = dir;
  corpus.generator_version = std::string(kGeneratorVersion);
  corpus.seed = config.seed;
  corpus.artifact_share = config.artifact_share;
  for (size_t t = 0; t < specs.size(); ++t) {
    const TrackSpec& spec = specs[t];
    TrackInfo info;
    info.id = spec.id;
    info.file = "music/" + spec.id + ".wav";
    info.style = std::string(style_name(spec.style));
    info.bpm = spec.bpm;
    info.duration_s = spec.duration_s;
    info.key = key_name(spec.key_root, spec.minor);
    info.sample_rate = config.sample_rate;
    info.first_beat_s = spec.first_beat_s;
    info.beat_times_s = beat_times_s(spec);
    info.split = splits[t];
    const std::vector<float> samples = synthesize_track(spec, config.sample_rate);
    if (auto ok = music::write_wav(corpus.track_path(info), samples, config.sample_rate); !ok)
      return std::unexpected(ok.error());
    if (progress) progress(++files_done, files_total, info.file);

    const std::vector<int> cast = track_cast(config, static_cast<int>(t));
    for (size_t k = 0; k < cast.size(); ++k) {
      const DancerProfile& dancer = pool[static_cast<size_t>(cast[k])];
      const size_t clip_index = t * cast.size() + k;
      const ClipPlan plan = make_clip_plan(config, spec, dancer, clip_index, events[clip_index]);
      ClipInfo clip;
      clip.id = plan.id;
      clip.track = spec.id;
      clip.dancer = dancer.id;
      clip.file = "motions/" + clip.id + ".motion";
      clip.fps = config.fps;
      const Dance dance = synthesize_clip(plan, skeleton);
      clip.frames = dance.frames();
      clip.artifacts = plan.artifacts.labels;
      for (const MoveLabel& m : dance.moves)
        clip.moves.push_back({m.name, m.start_frame, m.end_frame, m.mirrored});
      const motion::Motion motion = to_motion(dance.poses, dance.roots, config.fps);
      if (auto ok = motion::write_motion(corpus.clip_path(clip), motion); !ok)
        return std::unexpected(ok.error());
      corpus.clips.push_back(std::move(clip));
      if (progress) progress(++files_done, files_total, corpus.clips.back().file);
    }
    corpus.tracks.push_back(std::move(info));
  }
  if (auto ok = write_manifest(corpus, dir); !ok) return std::unexpected(ok.error());
  return corpus;
}

}  // namespace dancerl::corpus
