// physics_bench corpus and twins: the corpus AUC, by window and paired with the clean twins
// (usage in physics_bench.cpp).

#include <algorithm>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "bench/physics_bench.hpp"
#include "core/motion/fk.hpp"
#include "core/motion/motion_file.hpp"
#include "synthesis/corpus.hpp"

namespace dancerl::bench {

struct Group {
  std::vector<double> imit, policy;
  std::vector<double> contact;  // minus the self_contact_force metric (higher: cleaner)
  int failed = 0;
};

int run_corpus(const corpus::Corpus& c, int stride) {
  physics::ScoreConfig config = bench_config();
  physics::Scorer scorer(config);
  if (!scorer.ok() || !use_imitator(scorer)) return 1;
  Group clean, artifact;
  std::map<std::string, Group> by_type;
  std::vector<double> clip_clean, clip_artifact;
  const double cpu0 = thread_cpu_s();
  int windows = 0;
  std::map<std::string, double> worst;  // per clip, its worst window's r_imit
  const bool ok = for_each_window(
      c, stride,
      [&](const corpus::ClipInfo& clip, int start, const motion::Motion& window,
          const corpus::ArtifactLabel* label) {
        auto s = scorer.score(window);
        if (!s) {
          std::fprintf(stderr, "%s@%d: %s\n", clip.id.c_str(), start, s.error().message.c_str());
          return false;
        }
        ++windows;
        auto [at, fresh] = worst.try_emplace(clip.id, s->r_imit);
        if (!fresh) at->second = std::min(at->second, s->r_imit);
        for (Group* g : {label ? &artifact : &clean, label ? &by_type[label->type] : nullptr}) {
          if (!g) continue;
          g->imit.push_back(s->r_imit);
          g->policy.push_back(s->r_policy);
          g->contact.push_back(-*s->metric("self_contact_force"));
          g->failed += s->failed ? 1 : 0;
        }
        return true;
      });
  if (!ok) return 1;
  for (const auto& clip : c.clips)
    if (auto at = worst.find(clip.id); at != worst.end())
      (clip.artifacts.empty() ? clip_clean : clip_artifact).push_back(at->second);
  const double cpu = thread_cpu_s() - cpu0;
  std::printf("corpus %s: %zu clips, %d windows of 150 frames at a %d-frame stride, %.1f s CPU\n",
              c.dir.c_str(), c.clips.size(), windows, stride, cpu);
  std::printf("  %-22s %8s %10s %10s %8s %8s\n", "group", "windows", "r_imit", "r_policy", "failed",
              "AUC");
  auto row = [&](const std::string& name, const Group& g, double a) {
    std::printf("  %-22s %8zu %10.4f %10.4f %8d", name.c_str(), g.imit.size(), mean(g.imit),
                mean(g.policy), g.failed);
    if (a >= 0) std::printf(" %8.3f", a);
    std::printf("\n");
  };
  row("clean", clean, -1);
  row("artifact (all)", artifact, auc(clean.imit, artifact.imit));
  for (const auto& [type, g] : by_type) row("  " + type, g, auc(clean.imit, g.imit));
  std::printf("  AUC of r_policy (eq. 1), all artifacts: %.3f\n",
              auc(clean.policy, artifact.policy));
  std::printf("  AUC of minus the self-contact force: all artifacts %.3f;",
              auc(clean.contact, artifact.contact));
  for (const auto& [type, g] : by_type)
    std::printf(" %s %.3f", type.c_str(), auc(clean.contact, g.contact));
  std::printf("\n");
  std::printf("  per clip (worst window): clean %zu mean %.4f, artifact %zu mean %.4f, AUC %.3f\n",
              clip_clean.size(), mean(clip_clean), clip_artifact.size(), mean(clip_artifact),
              auc(clip_clean, clip_artifact));
  std::printf("  goal: AUC of r_imit >= 0.8\n");
  return 0;
}

// The corpus AUC paired: every artifact event of the corpus against its clip's clean twin
// (corpus::synthesize_clip without the artifacts: the same music, dancer and no-jump ranges,
// none of the clip's events), the 5 s window centred on the event scored in both. Flags a
// window whose twin dances other moves (possible after a skate) or that holds another event.
int run_twins(const corpus::Corpus& c) {
  if (c.generator_version != corpus::kGeneratorVersion || c.tracks.empty() || c.clips.empty() ||
      c.clips.size() % c.tracks.size() != 0) {
    std::fprintf(stderr, "twins: %s is not a corpus of this generator (%.*s)\n", c.dir.c_str(),
                 static_cast<int>(corpus::kGeneratorVersion.size()),
                 corpus::kGeneratorVersion.data());
    return 1;
  }
  corpus::CorpusConfig config;
  config.seed = c.seed;
  config.artifact_share = c.artifact_share;
  config.tracks = static_cast<int>(c.tracks.size());
  config.dancers_per_track = static_cast<int>(c.clips.size() / c.tracks.size());
  config.fps = c.clips.front().fps;
  physics::Scorer scorer(bench_config());
  if (!scorer.ok() || !use_imitator(scorer)) return 1;
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);  // make_corpus's
  struct Pairs {
    std::vector<double> twin, artifact;
    int twin_failed = 0, artifact_failed = 0, twin_higher = 0;
  };
  std::map<std::string, Pairs> by_type;
  Pairs all, single;  // single: one event in the window, the same moves in both
  const double cpu0 = thread_cpu_s();
  for (size_t i = 0; i < c.clips.size(); ++i) {
    const corpus::ClipInfo& clip = c.clips[i];
    if (clip.artifacts.empty()) continue;
    auto plan = corpus::plan_clip(config, static_cast<int>(i));
    if (!plan) {
      std::fprintf(stderr, "twins: %s\n", plan.error().message.c_str());
      return 1;
    }
    auto file = motion::read_motion(c.clip_path(clip));
    if (!file) {
      std::fprintf(stderr, "%s\n", file.error().message.c_str());
      return 1;
    }
    const corpus::Dance with = corpus::synthesize_clip(*plan, skeleton, true);
    const corpus::Dance without = corpus::synthesize_clip(*plan, skeleton, false);
    const motion::Motion artifact = corpus::to_motion(with.poses, with.roots, config.fps);
    const motion::Motion twin = corpus::to_motion(without.poses, without.roots, config.fps);
    // The regenerated clip must be the file: otherwise the settings read back are not the
    // ones the corpus was made with.
    if (plan->id != clip.id || artifact.frames() != file->frames() ||
        (artifact.root_position - file->root_position).cwiseAbs().maxCoeff() > 1e-6 ||
        (artifact.local_rotation - file->local_rotation).cwiseAbs().maxCoeff() > 1e-6) {
      std::fprintf(stderr, "twins: clip %s does not regenerate from the manifest's settings\n",
                   clip.id.c_str());
      return 1;
    }
    // Where the two dances stop being the same choreography: the choreographer picks moves
    // from where the body stands, and a skate leaves the body elsewhere, so after a skate the
    // twin may dance other moves.
    auto same = [](const corpus::MoveLabel& x, const corpus::MoveLabel& y) {
      return x.name == y.name && x.start_frame == y.start_frame && x.end_frame == y.end_frame &&
             x.mirrored == y.mirrored;
    };
    const auto [w, o] = std::mismatch(with.moves.begin(), with.moves.end(), without.moves.begin(),
                                      without.moves.end(), same);
    constexpr int kNever = std::numeric_limits<int>::max();
    const int same_moves_until = std::min(w == with.moves.end() ? kNever : w->start_frame,
                                          o == without.moves.end() ? kNever : o->start_frame);
    const int n = std::min(artifact.frames(), twin.frames());
    for (const auto& label : clip.artifacts) {
      const int mid = (label.start_frame + label.end_frame) / 2;
      const int start = std::clamp(mid - 75, 0, std::max(n - 150, 0));
      const int frames = std::min(150, n - start);
      std::string other;  // another event of the clip inside this window
      for (const auto& l : clip.artifacts)
        if (&l != &label && l.start_frame < start + frames && l.end_frame > start) other = l.type;
      const bool diverged = same_moves_until < start + frames;
      auto a = scorer.score(motion::slice(artifact, start, frames));
      auto t = scorer.score(motion::slice(twin, start, frames));
      if (!a || !t) {
        std::fprintf(stderr, "%s@%d: %s\n", clip.id.c_str(), start,
                     (!a ? a.error() : t.error()).message.c_str());
        return 1;
      }
      // How far the artifact moves the reference: the largest joint displacement (m); after a
      // skate mostly the distance it slid the body.
      const auto pa =
          motion::forward_kinematics(motion::slice(artifact, start, frames), skeleton).positions;
      const auto pt =
          motion::forward_kinematics(motion::slice(twin, start, frames), skeleton).positions;
      double moved = 0;
      for (int f = 0; f < frames; ++f)
        for (int j = 0; j < motion::kNumJoints; ++j)
          moved = std::max(moved, (pa.block<1, 3>(f, 3 * j) - pt.block<1, 3>(f, 3 * j)).norm());
      std::printf(
          "  %-8s %-17s frames %4d..%4d  moved %.2f m  twin %.3f %-11s  artifact %.3f %-11s",
          clip.id.c_str(), label.type.c_str(), start, start + frames, moved, t->r_imit,
          t->failure.c_str(), a->r_imit, a->failure.c_str());
      if (diverged) std::printf("  moves differ from frame %d", same_moves_until);
      if (!other.empty()) std::printf("  window also holds %s", other.c_str());
      std::printf("\n");
      Pairs* clean_pair = !diverged && other.empty() ? &single : nullptr;
      for (Pairs* p : {&all, &by_type[label.type], clean_pair}) {
        if (!p) continue;
        p->twin.push_back(t->r_imit);
        p->artifact.push_back(a->r_imit);
        p->twin_failed += t->failed ? 1 : 0;
        p->artifact_failed += a->failed ? 1 : 0;
        p->twin_higher += t->r_imit > a->r_imit ? 1 : 0;
      }
    }
  }
  std::printf("corpus %s: %zu artifact events, each against its clip's clean twin, %.1f s CPU\n",
              c.dir.c_str(), all.twin.size(), thread_cpu_s() - cpu0);
  std::printf("  %-22s %6s %12s %12s %14s %10s %8s\n", "type", "pairs", "twin r_imit",
              "artif. r_imit", "failed t / a", "twin > a", "AUC");
  auto row = [](const std::string& name, const Pairs& p) {
    std::printf("  %-22s %6zu %12.4f %12.4f %8d / %-3d %6d (%3.0f %%) %8.3f\n", name.c_str(),
                p.twin.size(), mean(p.twin), mean(p.artifact), p.twin_failed, p.artifact_failed,
                p.twin_higher, 100.0 * p.twin_higher / std::max<size_t>(p.twin.size(), 1),
                auc(p.twin, p.artifact));
  };
  row("all", all);
  for (const auto& [type, p] : by_type) row("  " + type, p);
  row("one event, same moves", single);
  std::printf(
      "  (AUC: the twins' windows against the artifact windows, unpaired, as in `corpus`;\n"
      "   one event, same moves: pairs whose window holds no other event and whose twin\n"
      "   dances the same moves to the window's end)\n");
  return 0;
}
}  // namespace dancerl::bench
