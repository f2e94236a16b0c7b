// Whole corpora: the default one (timed, every clip checked), determinism, the CLI, and the
// beat tracker of core/music on every corpus track.

#include "synthesis/corpus.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "core/motion/fk.hpp"
#include "core/motion/motion_file.hpp"
#include "core/music/audio.hpp"
#include "core/music/features.hpp"
#include "synthesis/music_synth.hpp"
#include "tests/synthesis/checks.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl::corpus {
namespace {

namespace fs = std::filesystem;
using dancerl::testing::run_dancerl;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

TEST(CorpusIntegration, DefaultCorpusIsMadeInUnderAMinuteAndEveryClipChecksOut) {
  const testing::TempDir dir_tmp("default_corpus");
  const std::string& dir = dir_tmp.path();
  // The generator is single-threaded: its process CPU time is its time on one core (the
  // wall time also counts waiting for other processes on a busy machine and for fsync).
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  const auto made = make_corpus(CorpusConfig{}, dir);
  const double cpu_s = double(std::clock() - c0) / CLOCKS_PER_SEC;
  const double wall_s = seconds_since(t0);
  ASSERT_TRUE(made) << made.error().message;
  size_t files = 0, bytes = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) ++files, bytes += e.file_size();
  std::printf(
      "default corpus: %zu tracks, %zu clips, %zu files, %.1f MB, made in %.1f s of one "
      "core (%.1f s wall)\n",
      made->tracks.size(), made->clips.size(), files, bytes / 1e6, cpu_s, wall_s);
  EXPECT_LT(cpu_s, 60.0);

  const auto corpus = load_corpus(dir);
  ASSERT_TRUE(corpus) << corpus.error().message;
  // Tracks: >= 16, >= 4 styles, test tracks never trained on and covering every style.
  EXPECT_GE(corpus->tracks.size(), 16u);
  std::set<std::string> styles, test_styles, test_tracks;
  for (const TrackInfo& t : corpus->tracks) {
    styles.insert(t.style);
    EXPECT_GE(t.duration_s, 20.0);
    EXPECT_LE(t.duration_s, 40.0);
    EXPECT_GE(t.bpm, 80.0);
    EXPECT_LE(t.bpm, 140.0);
    EXPECT_GT(t.beat_times_s.size(), 30u);
    if (t.split == Split::kTest) test_styles.insert(t.style), test_tracks.insert(t.id);
  }
  EXPECT_GE(styles.size(), 4u);
  EXPECT_EQ(test_styles, styles);
  EXPECT_LT(test_tracks.size(), corpus->tracks.size() / 2);
  for (const Window& w : windows(*corpus, Split::kTrain))
    EXPECT_FALSE(test_tracks.contains(corpus->clips[static_cast<size_t>(w.clip)].track));
  EXPECT_GT(windows(*corpus, Split::kTest).size(), 100u);

  // Clips: several dancers per track, the whole track long; ~15% labelled imperfect.
  std::map<std::string, int> dancers_per_track, events;
  int imperfect = 0;
  double overall_fastest = 0;
  const motion::Skeleton sk = motion::make_skeleton(1.70);
  for (const ClipInfo& c : corpus->clips) {
    ++dancers_per_track[c.track];
    const TrackInfo* t = corpus->find_track(c.track);
    EXPECT_EQ(c.frames, static_cast<int>(std::floor(t->duration_s * 30.0)));
    const auto m = motion::read_motion(corpus->clip_path(c));
    ASSERT_TRUE(m) << m.error().message;
    ASSERT_EQ(m->frames(), c.frames);
    imperfect += !c.artifacts.empty();
    // Frames an event touches (with a second of margin for skating's after-effects).
    std::vector<bool> flawed(static_cast<size_t>(c.frames), false);
    for (const ArtifactLabel& a : c.artifacts) {
      ++events[a.type];
      for (int f = std::max(0, a.start_frame - 1); f < std::min(c.frames, a.end_frame + 30); ++f)
        flawed[static_cast<size_t>(f)] = true;
      const testing::FootStats in = testing::foot_stats(*m, sk, a.start_frame, a.end_frame);
      if (a.type == kFloating) {
        int up = 0;
        for (const double z : in.lowest_sole) up += z > 0.15;
        EXPECT_GE(up, (a.end_frame - a.start_frame) / 2) << c.id;
      } else if (a.type == kFootSkate) {
        EXPECT_GT(in.max_support_slide, testing::kMaxSupportSlide) << c.id;
      }
    }
    // Clean stretches: soles never below the floor, supporting feet never slide.
    int begin = 0;
    for (int f = 0; f <= c.frames; ++f) {
      if (f < c.frames && !flawed[static_cast<size_t>(f)]) continue;
      if (f - begin > 2) {
        const testing::FootStats s = testing::foot_stats(*m, sk, begin, f);
        EXPECT_GE(s.min_sole_z, -1e-6) << c.id << " frames " << begin << ".." << f;
        EXPECT_EQ(s.slides, 0) << c.id << " frames " << begin << ".." << f << ", max "
                               << s.max_support_slide;
        // No arm through the body, no leg through the other (5 mm of slack).
        std::string where;
        EXPECT_LE(testing::max_intrusion(*m, sk, begin, f, &where), 0.005) << c.id << ": " << where;
      }
      begin = f + 1;
    }
    // Performable speeds: no joint of a clean clip faster than a kicking foot (before the
    // turn-rate cap of choreography.cpp, hands flipped at up to 35 m/s).
    if (c.artifacts.empty()) {
      const auto p = motion::forward_kinematics(*m, sk).positions;
      double fastest = 0;
      for (int f = 0; f + 1 < c.frames; ++f)
        for (int j = 0; j < motion::kNumJoints; ++j)
          fastest = std::max(fastest, 30.0 * (p.block<1, 3>(f + 1, 3 * j) - p.block<1, 3>(f, 3 * j)).norm());
      EXPECT_LT(fastest, 15.0) << c.id;
      overall_fastest = std::max(overall_fastest, fastest);
    }
  }
  std::printf("fastest joint of any clean clip: %.1f m/s\n", overall_fastest);
  for (const auto& [track, n] : dancers_per_track) EXPECT_GE(n, 3) << track;
  const int clips = static_cast<int>(corpus->clips.size());
  EXPECT_NEAR(imperfect, 0.15 * clips, 1.0);
  EXPECT_GT(events[std::string(kArmThroughBody)], 0);
  EXPECT_GT(events[std::string(kFootSkate)], 0);
  EXPECT_GT(events[std::string(kFloating)], 0);
}

TEST(CorpusIntegration, SameSeedGivesTheSameBytes) {
  CorpusConfig config;
  config.tracks = 5;
  config.dancers_per_track = 2;
  config.artifact_share = 0.5;
  const testing::TempDir a_tmp("same_seed_a"), b_tmp("same_seed_b");
  const std::string &a = a_tmp.path(), &b = b_tmp.path();
  const testing::TempDir c_tmp("other_seed");
  const std::string& c = c_tmp.path();
  ASSERT_TRUE(make_corpus(config, a));
  ASSERT_TRUE(make_corpus(config, b));
  config.seed = 2;
  ASSERT_TRUE(make_corpus(config, c));
  int files = 0, differ_from_other = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    EXPECT_EQ(testing::file_hash(e.path().string()),
              testing::file_hash((fs::path(b) / rel).string()))
        << rel;
    differ_from_other +=
        testing::file_hash(e.path().string()) != testing::file_hash((fs::path(c) / rel).string());
    ++files;
  }
  EXPECT_EQ(files, 5 + 10 + 1);
  EXPECT_EQ(differ_from_other, files);
}

// plan_clip + synthesize_clip give the clip make_corpus wrote, and without artifacts its
// clean twin: the arm and floating events change only their labels' frames, skating the
// grounding from its label on; a clean clip's twin is the clip.
TEST(CorpusIntegration, EveryClipRegeneratesFromItsPlanAndItsTwinLacksOnlyTheArtifacts) {
  CorpusConfig config;
  config.tracks = 5;
  config.dancers_per_track = 2;
  config.artifact_share = 0.5;
  const testing::TempDir tmp("clip_plans");
  ASSERT_TRUE(make_corpus(config, tmp.path()));
  const auto corpus = load_corpus(tmp.path());
  ASSERT_TRUE(corpus) << corpus.error().message;
  ASSERT_EQ(corpus->clips.size(), 10u);
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  int with_events = 0;
  for (size_t i = 0; i < corpus->clips.size(); ++i) {
    const ClipInfo& clip = corpus->clips[i];
    const auto plan = plan_clip(config, static_cast<int>(i));
    ASSERT_TRUE(plan) << plan.error().message;
    EXPECT_EQ(plan->id, clip.id);
    ASSERT_EQ(plan->artifacts.labels.size(), clip.artifacts.size()) << clip.id;
    const auto file = motion::read_motion(corpus->clip_path(clip));
    ASSERT_TRUE(file) << file.error().message;
    const Dance with = synthesize_clip(*plan, skeleton);
    const Dance without = synthesize_clip(*plan, skeleton, false);
    const motion::Motion a = to_motion(with.poses, with.roots, config.fps);
    const motion::Motion t = to_motion(without.poses, without.roots, config.fps);
    ASSERT_EQ(a.frames(), file->frames()) << clip.id;
    EXPECT_LE((a.local_rotation - file->local_rotation).cwiseAbs().maxCoeff(), 1e-6) << clip.id;
    EXPECT_LE((a.root_position - file->root_position).cwiseAbs().maxCoeff(), 1e-6) << clip.id;
    ASSERT_EQ(t.frames(), a.frames()) << clip.id;
    auto differs = [&](int f) {
      return !a.local_rotation.row(f).isApprox(t.local_rotation.row(f), 1e-12) ||
             !a.root_position.row(f).isApprox(t.root_position.row(f), 1e-12);
    };
    bool skates = false;
    for (const ArtifactLabel& label : clip.artifacts) {
      skates = skates || label.type == kFootSkate;
      int changed = 0;
      for (int f = label.start_frame; f < label.end_frame; ++f) changed += differs(f);
      EXPECT_GT(changed, (label.end_frame - label.start_frame) / 2) << clip.id << " " << label.type;
    }
    with_events += !clip.artifacts.empty();
    if (skates) continue;
    // The arm and floating events leave the choreography alone (after a skate the body
    // stands elsewhere, and the choreographer picks moves from where it stands).
    ASSERT_EQ(with.moves.size(), without.moves.size()) << clip.id;
    for (size_t k = 0; k < with.moves.size(); ++k) {
      EXPECT_EQ(with.moves[k].name, without.moves[k].name) << clip.id;
      EXPECT_EQ(with.moves[k].start_frame, without.moves[k].start_frame) << clip.id;
    }
    for (int f = 0; f < a.frames(); ++f) {
      bool in_label = false;
      for (const ArtifactLabel& label : clip.artifacts)
        in_label = in_label || (f >= label.start_frame && f < label.end_frame);
      if (!in_label) {
        EXPECT_FALSE(differs(f)) << clip.id << " frame " << f;
      }
    }
  }
  EXPECT_EQ(with_events, 5);
  EXPECT_FALSE(plan_clip(config, 10));
  EXPECT_FALSE(plan_clip(config, -1));
}

TEST(CorpusIntegration, CommandLineMakesAndDescribesACorpus) {
  const testing::TempDir dir_tmp("cli_corpus");
  const std::string& dir = dir_tmp.path();
  auto r = run_dancerl("corpus make --out " + dir + " --tracks 2 --dancers 2 --seed 9");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("2 tracks"), std::string::npos) << r.output;
  r = run_dancerl("corpus info " + dir + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["tracks"], 2);
  EXPECT_EQ(j["clips"], 4);
  EXPECT_EQ(j["seed"], 9);
  r = run_dancerl("corpus info " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("tracks per style"), std::string::npos) << r.output;
  // Bad input: one line naming the problem, non-zero exit.
  r = run_dancerl("corpus info " + dir + "/nowhere");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("nowhere/manifest.json"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  r = run_dancerl("corpus make --out " + dir + " --artifact-share 2");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--artifact-share"), std::string::npos) << r.output;
}

// On every track of the default corpus, core/music's beat tracker finds
// >= 95% of the true beats within +-2 frames (67 ms) with <= 5% spurious beats.
TEST(CorpusIntegration, BeatTrackerFindsTheBeatsOfEveryCorpusTrack) {
  const CorpusConfig config;
  const testing::TempDir dir_tmp("beat_tracks");
  const std::string& dir = dir_tmp.path();
  constexpr double tolerance_s = 2.0 / 30.0;
  int failing = 0;
  std::printf(
      "track style      bpm  true found spurious  found%% spurious%%  mean|err| ms  tempo\n");
  for (int t = 0; t < config.tracks; ++t) {
    const TrackSpec spec =
        make_track_spec(config.seed, t, kStyles[static_cast<size_t>(t % kNumStyles)]);
    const std::string path = dir + "/" + spec.id + ".wav";
    ASSERT_TRUE(
        music::write_wav(path, synthesize_track(spec, config.sample_rate), config.sample_rate));
    const auto features = music::load_music_features(path);
    ASSERT_TRUE(features) << features.error().message;
    const std::vector<double> truth = beat_times_s(spec);
    const std::vector<double>& found = features->beat_times_s;
    int hit = 0, spurious = 0;
    double error_sum = 0;
    for (const double b : truth) {
      double best = 1e9;
      for (const double f : found) best = std::min(best, std::abs(f - b));
      if (best <= tolerance_s) ++hit, error_sum += best;
    }
    for (const double f : found) {
      double best = 1e9;
      for (const double b : truth) best = std::min(best, std::abs(f - b));
      spurious += best > tolerance_s;
    }
    const double hit_rate = double(hit) / truth.size();
    const double spurious_rate = found.empty() ? 1.0 : double(spurious) / found.size();
    std::printf("%-5s %-9s %5.0f %5zu %5zu %8d %7.1f %9.1f %12.1f %6.1f\n", spec.id.c_str(),
                std::string(style_name(spec.style)).c_str(), spec.bpm, truth.size(), found.size(),
                spurious, 100 * hit_rate, 100 * spurious_rate, hit ? 1000 * error_sum / hit : 0.0,
                features->tempo_bpm);
    EXPECT_GE(hit_rate, 0.95) << spec.id << " (" << style_name(spec.style) << ", " << spec.bpm
                              << " BPM)";
    EXPECT_LE(spurious_rate, 0.05)
        << spec.id << " (" << style_name(spec.style) << ", " << spec.bpm << " BPM)";
    failing += hit_rate < 0.95 || spurious_rate > 0.05;
  }
  std::printf("%d of %d tracks below the required figures\n", failing, config.tracks);
}

}  // namespace
}  // namespace dancerl::corpus
