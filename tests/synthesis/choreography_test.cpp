#include "synthesis/choreography.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <set>

#include "core/motion/fk.hpp"
#include "tests/synthesis/checks.hpp"

namespace dancerl::corpus {
namespace {

// A dance of 8 bars in the given style by dancer `d`.
Dance short_dance(Style style, int d, uint64_t seed = 3) {
  DanceRequest r;
  r.track = make_track_spec(seed, static_cast<int>(style), style);
  r.track.bars = 8;
  r.track.duration_s = r.track.first_beat_s + r.track.bars * 240.0 / r.track.bpm + 1.2;
  r.dancer = make_dancer(seed, d);
  r.seed = seed * 100 + static_cast<uint64_t>(d);
  return synthesize_dance(r, motion::make_skeleton(1.70));
}

// Bailando's beat alignment score (docs/method.md): kinematic beats are the local minima of
// the mean joint speed smoothed by a Gaussian (sigma 5 frames).
double beat_alignment(const motion::Motion& m, const std::vector<double>& beat_frames) {
  const motion::Kinematics k = motion::forward_kinematics(m, motion::make_skeleton(1.70));
  const int n = m.frames();
  std::vector<double> speed(static_cast<size_t>(n), 0.0), smooth(static_cast<size_t>(n), 0.0);
  for (int f = 1; f < n; ++f)
    speed[static_cast<size_t>(f)] = (k.positions.row(f) - k.positions.row(f - 1)).norm();
  speed[0] = speed[1];
  for (int f = 0; f < n; ++f) {
    double sum = 0, weight = 0;
    for (int d = -15; d <= 15; ++d) {
      const int g = std::clamp(f + d, 0, n - 1);
      const double w = std::exp(-d * d / 50.0);
      sum += w * speed[static_cast<size_t>(g)];
      weight += w;
    }
    smooth[static_cast<size_t>(f)] = sum / weight;
  }
  std::vector<int> minima;
  for (int f = 1; f + 1 < n; ++f)
    if (smooth[static_cast<size_t>(f)] < smooth[static_cast<size_t>(f - 1)] &&
        smooth[static_cast<size_t>(f)] < smooth[static_cast<size_t>(f + 1)])
      minima.push_back(f);
  double score = 0;
  for (const double b : beat_frames) {
    double best = 1e9;
    for (const int k2 : minima) best = std::min(best, std::abs(k2 - b));
    score += std::exp(-best * best / (2 * 9.0));
  }
  return score / beat_frames.size();
}

TEST(Choreography, TheLibraryHasAtLeastTwelveMovesThatStartAndEndStanding) {
  const auto library = move_library();
  EXPECT_GE(library.size(), 12u);
  std::set<std::string_view> names;
  MoveContext c;
  for (const MoveDef& m : library) {
    names.insert(m.name);
    for (const double b : {0.0, double(m.beats)}) {
      const MoveFrame f = evaluate_move(m, b, c, false);
      EXPECT_TRUE(f.planted[0] && f.planted[1]) << m.name << " at " << b;
      EXPECT_FALSE(f.airborne) << m.name;
    }
    EXPECT_DOUBLE_EQ(evaluate_move(m, 0.0, c, false).heading_delta, 0.0) << m.name;
    // Mirroring swaps the sides.
    for (double b = 0; b < m.beats; b += 0.05) {
      const MoveFrame a = evaluate_move(m, b, c, false), mirrored = evaluate_move(m, b, c, true);
      EXPECT_EQ(a.planted[0], mirrored.planted[1]) << m.name;
      EXPECT_NEAR(a.weight_left, 1.0 - mirrored.weight_left, 1e-12) << m.name;
      EXPECT_NEAR(a.heading_delta, -mirrored.heading_delta, 1e-12) << m.name;
    }
  }
  EXPECT_EQ(names.size(), library.size());
  EXPECT_EQ(find_move("kick"), 5);
  EXPECT_EQ(find_move("moonwalk"), -1);
}

TEST(Choreography, DancesAreGroundedAnatomicalAndOnTheBeat) {
  const motion::Skeleton sk = motion::make_skeleton(1.70);
  double sum_on = 0, sum_off = 0;
  int dances = 0;
  for (const Style style : kStyles) {
    for (int d = 0; d < 2; ++d) {
      const Dance dance = short_dance(style, d);
      const motion::Motion m = to_motion(dance.poses, dance.roots, dance.fps);
      const std::string what = std::string(style_name(style)) + " dancer " + std::to_string(d);
      // Frames: the whole track, covered by the moves in order.
      DanceRequest r;
      r.track = make_track_spec(3, static_cast<int>(style), style);
      EXPECT_EQ(dance.moves.front().start_frame, 0);
      for (size_t i = 1; i < dance.moves.size(); ++i)
        EXPECT_EQ(dance.moves[i].start_frame, dance.moves[i - 1].end_frame);
      EXPECT_EQ(dance.moves.back().end_frame, dance.frames());
      EXPECT_TRUE(m.root_position.allFinite() && m.local_rotation.allFinite());
      // Floor: soles never below it, supporting feet never slide.
      const testing::FootStats feet = testing::foot_stats(m, sk);
      EXPECT_GE(feet.min_sole_z, -1e-6) << what;
      EXPECT_EQ(feet.slides, 0) << what << ": max " << feet.max_support_slide << " m/frame";
      EXPECT_GT(feet.support_pairs, m.frames()) << what;
      // Hips turn a planted leg at most ~40 degrees.
      EXPECT_LT(dance.max_plant_yaw_error, 0.7) << what;
      // Knees and elbows are hinges that flex only their own way.
      for (int f = 0; f < m.frames(); ++f) {
        for (const int knee : {motion::kLeftKnee, motion::kRightKnee}) {
          const Vec3 aa = m.rotation(f, knee);
          EXPECT_GE(aa.x(), 0.0);
          EXPECT_LE(aa.x(), 2.6);
          EXPECT_NEAR(aa.tail<2>().norm(), 0.0, 1e-9);
        }
        EXPECT_LE(m.rotation(f, motion::kLeftElbow).z(), 1e-9);
        EXPECT_GE(m.rotation(f, motion::kRightElbow).z(), -1e-9);
      }
      // The dancer travels but stays on the stage.
      double furthest = 0, travelled = 0;
      for (int f = 0; f < m.frames(); ++f) {
        furthest = std::max(furthest, m.root_position.row(f).head<2>().norm());
        if (f > 0)
          travelled += (m.root_position.row(f) - m.root_position.row(f - 1)).head<2>().norm();
      }
      EXPECT_LT(furthest, 2.5) << what;
      EXPECT_GT(travelled, 0.5) << what;
      // Beat-synchronous: kinematic beats line up with the music's beats, not half a beat off.
      const TrackSpec& spec = r.track;
      std::vector<double> on, off;
      for (int k = 0; k < 4 * 8; ++k) {
        const double t = spec.first_beat_s + k * 60.0 / spec.bpm;
        on.push_back(t * 30.0);
        off.push_back((t + 30.0 / spec.bpm) * 30.0);
      }
      const double bas_on = beat_alignment(m, on), bas_off = beat_alignment(m, off);
      std::printf("%-24s %4d frames %2zu moves  BAS on the beat %.3f, half a beat off %.3f\n",
                  what.c_str(), m.frames(), dance.moves.size(), bas_on, bas_off);
      EXPECT_GT(bas_on, bas_off - 0.05) << what << ": not against the beat";
      sum_on += bas_on;
      sum_off += bas_off;
      ++dances;
    }
  }
  // Over all dances the kinematic beats clearly prefer the music's beats.
  std::printf("mean BAS on the beat %.3f, half a beat off %.3f\n", sum_on / dances,
              sum_off / dances);
  EXPECT_GT(sum_on / dances, sum_off / dances + 0.1);
}

TEST(Choreography, JumpsLeaveTheFloorOnABallisticArc) {
  const motion::Skeleton sk = motion::make_skeleton(1.70);
  int flights = 0;
  for (int d = 0; d < 8 && flights < 3; ++d) {
    const Dance dance = short_dance(Style::kBreakbeat, d, 7);
    const motion::Motion m = to_motion(dance.poses, dance.roots, dance.fps);
    const testing::FootStats feet = testing::foot_stats(m, sk);
    for (int f = 1; f + 1 < dance.frames(); ++f) {
      if (!(dance.airborne[static_cast<size_t>(f - 1)] && dance.airborne[static_cast<size_t>(f)] &&
            dance.airborne[static_cast<size_t>(f + 1)]))
        continue;
      const double second =
          (m.root_position(f + 1, 2) - 2 * m.root_position(f, 2) + m.root_position(f - 1, 2)) *
          900.0;
      EXPECT_NEAR(second, -9.81, 1e-6);
    }
    for (int f = 0; f < dance.frames();) {
      if (!dance.airborne[static_cast<size_t>(f)]) {
        ++f;
        continue;
      }
      int e = f;
      while (e < dance.frames() && dance.airborne[static_cast<size_t>(e)]) ++e;
      EXPECT_GT(feet.lowest_sole[static_cast<size_t>((f + e) / 2)], 0.04)
          << "mid-flight both feet are up";
      ++flights;
      f = e;
    }
  }
  EXPECT_GE(flights, 1);
}

TEST(Choreography, DancersDiffer) {
  const Dance a = short_dance(Style::kHouse, 0), b = short_dance(Style::kHouse, 1);
  std::string sa, sb;
  for (const auto& m : a.moves) sa += m.name + " ";
  for (const auto& m : b.moves) sb += m.name + " ";
  EXPECT_NE(sa, sb);
  const Dance again = short_dance(Style::kHouse, 0);
  ASSERT_EQ(a.frames(), again.frames());
  for (int f = 0; f < a.frames(); ++f)
    EXPECT_EQ(a.roots[static_cast<size_t>(f)], again.roots[static_cast<size_t>(f)]);
}

}  // namespace
}  // namespace dancerl::corpus
