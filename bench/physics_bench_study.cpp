// physics_bench study: what separates the corpus's artifact windows from its clean ones. The
// windows of `corpus` (5 s, the same groups), imitated once each; for every window a set of
// statistics of the imitation (higher: cleaner), each with its AUC over all artifacts and per
// kind, so that eq. 5's terms, the failure, the body distance, the self-contact force and the
// residual can be compared on the same simulations (experiments/imitation-policy/).
//
//   physics_bench study [--corpus DIR] [--stride FRAMES] [--imitator POLICY] [--dump FILE]
//
// --dump FILE writes every window's frames as CSV (one line a frame): window, clip, start,
// type, whether the frame lies inside the artifact's label, eq. 5's four weighted terms,
// the body distance (m), the self-contact force and the residual force (x body weight), and
// whether the imitation had failed by then, and eq. 5 of the kinematic floor (r(t) against
// the reference's hinge projection), the residual torque (x body weight x height).

#include <algorithm>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench/physics_bench.hpp"
#include "core/metrics/penetration.hpp"
#include "core/physics/humanoid.hpp"
#include "core/physics/rewards.hpp"
#include "core/physics/tracking_control.hpp"
#include "core/physics/tracking_imitator.hpp"

namespace dancerl::bench {
namespace {

constexpr int kWindow = 150;  // 5 s at 30 fps, as `corpus`
constexpr int kSecond = 30;   // frames of the worst-second statistics

struct Window {
  std::string type;      // empty: clean
  int label_begin = -1;  // the overlapping label's frames within the window, [begin, end)
  int label_end = -1;
  physics::Imitation imitation;
  physics::ImitationReward imit;
  physics::PolicyReward policy;
  physics::ImitationReward floor;  // eq. 5 of the reference against its hinge projection
  double penetration_reference = 0, penetration_imitated = 0;  // metrics::penetration's rate
};

// The reference as the humanoid's hinges can hold it: every joint's rotation fitted to its
// three hinges within their limits (the PD's targets, tracking::hinge_goal), the root as it
// is. Eq. 5 against it is what a perfect tracker would score: the kinematic floor.
motion::Motion hinge_projection(const physics::Humanoid& h, const motion::Motion& m) {
  motion::Motion out = m;
  for (int f = 0; f < m.frames(); ++f)
    for (int j = 1; j < motion::kNumJoints; ++j) {
      const auto& spec = h.joint(j).spec;
      const motion::Quat q = motion::axis_angle_to_quat(m.rotation(f, j)).normalized();
      const motion::Vec3 goal = physics::tracking::hinge_goal(spec, q);
      out.set_rotation(f, j, motion::quat_to_axis_angle(physics::hinge_quat(spec.axes, goal)));
    }
  return out;
}

// The lowest mean of `v` over `span` consecutive entries.
double worst_span_mean(const std::vector<double>& v, int span) {
  const int n = static_cast<int>(v.size());
  if (n == 0) return 0;
  span = std::min(span, n);
  double sum = 0, worst = 1e300;
  for (int i = 0; i < n; ++i) {
    sum += v[i];
    if (i >= span) sum -= v[i - span];
    if (i >= span - 1) worst = std::min(worst, sum / span);
  }
  return worst;
}

struct Statistic {
  std::string name;
  std::function<double(const Window&)> value;  // higher: cleaner
};

std::vector<Statistic> statistics() {
  auto term = [](int s) { return [s](const Window& w) { return w.imit.terms[s]; }; };
  auto mean_of = [](const std::vector<double>& v) { return mean(v); };
  auto max_of = [](const std::vector<double>& v) {
    return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
  };
  return {
      {"r_imit (eq. 5)", [](const Window& w) { return w.imit.total; }},
      {"  local rotation term", term(physics::kLocalRotation)},
      {"  joint velocity term", term(physics::kJointVelocity)},
      {"  world position term", term(physics::kWorldPosition)},
      {"  global rotation term", term(physics::kGlobalRotation)},
      {"kinematic floor (eq. 5, hinge projection)", [](const Window& w) { return w.floor.total; }},
      {"r_imit - floor", [](const Window& w) { return w.imit.total - w.floor.total; }},
      {"-penetration rate of the reference",
       [](const Window& w) { return -w.penetration_reference; }},
      {"-penetration rate of the imitation",
       [](const Window& w) { return -w.penetration_imitated; }},
      {"r_policy (eq. 1)", [](const Window& w) { return w.policy.total; }},
      {"  its eq. 5 part (0 after failing)", [](const Window& w) { return w.policy.imitation; }},
      {"  its residual part", [](const Window& w) { return w.policy.residual; }},
      {"not failed", [](const Window& w) { return w.imitation.failed ? 0.0 : 1.0; }},
      {"-mean body distance",
       [=](const Window& w) { return -mean_of(w.imitation.body_distance_m); }},
      {"-max body distance", [=](const Window& w) { return -max_of(w.imitation.body_distance_m); }},
      {"-mean self-contact force",
       [=](const Window& w) { return -mean_of(w.imitation.self_contact_force_bw); }},
      {"-max self-contact force",
       [=](const Window& w) { return -max_of(w.imitation.self_contact_force_bw); }},
      {"-mean residual force",
       [](const Window& w) { return -w.imitation.mean_residual_force_bw(); }},
      {"-max residual force", [](const Window& w) { return -w.imitation.max_residual_force_bw(); }},
      {"worst 1 s of r(t) (eq. 5)",
       [](const Window& w) { return worst_span_mean(w.imit.per_frame, kSecond); }},
      {"worst 1 s of eq. 1 per frame",
       [](const Window& w) { return worst_span_mean(w.policy.per_frame, kSecond); }},
      {"-worst 1 s of body distance",
       [](const Window& w) {
         std::vector<double> minus = w.imitation.body_distance_m;
         for (double& d : minus) d = -d;
         return worst_span_mean(minus, kSecond);
       }},
  };
}

void dump_frames(std::FILE* out, int index, const std::string& clip, int start, const Window& w) {
  const int n = static_cast<int>(w.imit.per_frame.size());
  for (int f = 0; f < n; ++f) {
    const auto& t = w.imit.per_frame_terms[f];
    const bool in_label = f >= w.label_begin && f < w.label_end;
    const double force =
        w.imitation.residual_wrench.row(f).head<3>().norm() / w.imitation.body_weight_n;
    const double torque = w.imitation.residual_wrench.row(f).tail<3>().norm() /
                          (w.imitation.body_weight_n * w.imitation.height_m);
    const bool failed = w.imitation.failed && f >= w.imitation.first_failed_frame;
    std::fprintf(out, "%d,%s,%d,%s,%d,%d,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%d,%.5f,%.5f\n", index,
                 clip.c_str(), start, w.type.empty() ? "clean" : w.type.c_str(), f,
                 in_label ? 1 : 0, t[0], t[1], t[2], t[3], w.imitation.body_distance_m[f],
                 w.imitation.self_contact_force_bw[f], force, failed ? 1 : 0, w.floor.per_frame[f],
                 torque);
  }
}

}  // namespace

int run_study(const corpus::Corpus& c, int stride, const std::string& dump) {
  const physics::ScoreConfig config = bench_config();
  physics::Scorer scorer(config);  // its humanoid: the skeleton and the tracker's body
  if (!scorer.ok()) return 1;
  const motion::Skeleton& skeleton = scorer.humanoid().skeleton();
  std::shared_ptr<const physics::Imitator> imitator;
  if (g_imitator.empty()) {
    imitator =
        std::make_shared<physics::TrackingImitator>(scorer.shared_humanoid(), config.imitator);
  } else {
    auto loaded = load_imitator(skeleton);
    if (!loaded) {
      std::fprintf(stderr, "%s\n", loaded.error().message.c_str());
      return 1;
    }
    imitator = *loaded;
  }
  std::FILE* out = nullptr;
  if (!dump.empty()) {
    out = std::fopen(dump.c_str(), "w");
    if (!out) {
      std::fprintf(stderr, "study: cannot write %s\n", dump.c_str());
      return 1;
    }
    std::fprintf(out,
                 "window,clip,start,type,frame,in_label,rot,vel,pos,glob,distance,contact,"
                 "residual,failed,floor,torque\n");
  }
  const std::vector<Statistic> stats = statistics();
  // values[s]: statistic s of every clean window, of every artifact window, per kind.
  std::vector<std::vector<double>> clean(stats.size()), artifact(stats.size());
  std::map<std::string, std::vector<std::vector<double>>> by_type;
  const double cpu0 = thread_cpu_s();
  int windows = 0;
  const bool ok = for_each_window(
      c, stride,
      [&](const corpus::ClipInfo& clip, int start, const motion::Motion& reference,
          const corpus::ArtifactLabel* label) {
        Window w;
        if (label) {
          w.type = label->type;
          w.label_begin = std::max(label->start_frame - start, 0);
          w.label_end = std::min(label->end_frame - start, kWindow);
        }
        auto imitation = imitator->imitate(reference);
        if (!imitation) {
          std::fprintf(stderr, "%s@%d: %s\n", clip.id.c_str(), start,
                       imitation.error().message.c_str());
          return false;
        }
        w.imitation = std::move(*imitation);
        auto imit =
            physics::imitation_reward(reference, w.imitation.imitated, skeleton, config.rewards);
        auto policy = physics::policy_reward(reference, w.imitation, skeleton, config.rewards);
        if (!imit || !policy) {
          std::fprintf(stderr, "%s@%d: %s\n", clip.id.c_str(), start,
                       (!imit ? imit.error() : policy.error()).message.c_str());
          return false;
        }
        w.imit = std::move(*imit);
        w.policy = std::move(*policy);
        auto floor = physics::imitation_reward(
            reference, hinge_projection(scorer.humanoid(), reference), skeleton, config.rewards);
        if (!floor) return false;
        w.floor = std::move(*floor);
        auto pen_ref = metrics::penetration(reference, skeleton);
        auto pen_sim = metrics::penetration(w.imitation.imitated, skeleton);
        if (!pen_ref || !pen_sim) return false;
        w.penetration_reference = pen_ref->rate;
        w.penetration_imitated = pen_sim->rate;
        if (out) dump_frames(out, windows, clip.id, start, w);
        ++windows;
        auto& kind = by_type[w.type];
        if (kind.empty()) kind.resize(stats.size());
        for (size_t s = 0; s < stats.size(); ++s) {
          const double v = stats[s].value(w);
          (w.type.empty() ? clean : artifact)[s].push_back(v);
          if (!w.type.empty()) kind[s].push_back(v);
        }
        return true;
      });
  if (!ok) return 1;
  if (out) std::fclose(out);
  by_type.erase("");
  std::printf("study %s: %d windows of %d frames at a %d-frame stride, %s, %.1f s CPU\n",
              c.dir.c_str(), windows, kWindow, stride,
              g_imitator.empty() ? "the PD tracker" : g_imitator.c_str(), thread_cpu_s() - cpu0);
  std::printf("  %-36s %9s %9s %7s", "statistic (higher: cleaner)", "clean", "artifact", "AUC");
  for (const auto& [type, v] : by_type) std::printf(" %17s", type.c_str());
  std::printf("\n");
  for (size_t s = 0; s < stats.size(); ++s) {
    std::printf("  %-36s %9.4f %9.4f %7.3f", stats[s].name.c_str(), mean(clean[s]),
                mean(artifact[s]), auc(clean[s], artifact[s]));
    for (const auto& [type, v] : by_type) std::printf(" %17.3f", auc(clean[s], v[s]));
    std::printf("\n");
  }
  return 0;
}

}  // namespace dancerl::bench
