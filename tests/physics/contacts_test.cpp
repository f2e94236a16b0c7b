// Contact filtering, tested on the compiled mjModel itself: the same poses are collided in
// the real model and in variants compiled from the same MJCF without the <exclude> list and
// without MuJoCo's parent filter, so a pair missing from the real model's contacts is known
// to overlap in that pose.
#include <gtest/gtest.h>

#include <random>
#include <set>
#include <utility>

#include "core/physics/humanoid.hpp"

namespace dancerl::physics {
namespace {

using namespace motion;
using Pair = std::pair<int, int>;  // SMPL joints, first < second

Pair ordered(int a, int b) {
  return a < b ? Pair(a, b) : Pair(b, a);
}

std::string without_excludes(const std::string& xml) {
  const size_t begin = xml.find("<contact>");
  const size_t end = xml.find("</contact>");
  EXPECT_NE(begin, std::string::npos);
  return xml.substr(0, begin) + xml.substr(end + std::string("</contact>").size());
}

std::string without_parent_filter(const std::string& xml) {
  const size_t option = xml.find("<option");
  const size_t close = xml.find("/>", option);
  return xml.substr(0, close) + "><flag filterparent=\"disable\"/></option>" +
         xml.substr(close + 2);
}

struct Model {
  std::unique_ptr<mjModel, ModelDeleter> model;
  DataPtr data;
  explicit Model(const std::string& xml) {
    auto m = compile_mjcf(xml);
    EXPECT_TRUE(m.has_value()) << m.error().message;
    model = std::move(*m);
    data = DataPtr(mj_makeData(model.get()));
  }
};

class Contacts : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto h = make_humanoid(make_skeleton(1.70));
    ASSERT_TRUE(h.has_value()) << h.error().message;
    humanoid_ = *h;
    no_excludes_ = std::make_unique<Model>(without_excludes(humanoid_->mjcf()));
    no_filters_ =
        std::make_unique<Model>(without_parent_filter(without_excludes(humanoid_->mjcf())));
  }
  static void TearDownTestSuite() {
    no_excludes_.reset();
    no_filters_.reset();
    humanoid_.reset();
  }

  // Body-body pairs in contact in pose `qpos` (the floor left out); `full` is set when the
  // contact buffer filled (pairs may then be missing).
  static std::set<Pair> pairs(const mjModel* m, mjData* d, const std::vector<double>& qpos,
                              bool* full = nullptr) {
    std::copy(qpos.begin(), qpos.end(), d->qpos);
    mj_kinematics(m, d);
    mj_collision(m, d);
    if (full) *full = d->ncon >= m->nconmax;
    std::set<Pair> out;
    for (int i = 0; i < d->ncon; ++i) {
      const int a = humanoid_->joint_of_geom(d->contact[i].geom1);
      const int b = humanoid_->joint_of_geom(d->contact[i].geom2);
      if (a >= 0 && b >= 0) out.insert(ordered(a, b));
    }
    return out;
  }

  static std::shared_ptr<const Humanoid> humanoid_;
  static std::unique_ptr<Model> no_excludes_, no_filters_;
};
std::shared_ptr<const Humanoid> Contacts::humanoid_;
std::unique_ptr<Model> Contacts::no_excludes_, Contacts::no_filters_;

bool adjacent(const Pair& p) {
  return kParents[p.second] == p.first;
}

TEST_F(Contacts, ModelKeepsTheParentFilterAndTheExcludeList) {
  const mjModel* m = humanoid_->model();
  EXPECT_EQ(m->opt.disableflags & mjDSBL_FILTERPARENT, 0);
  const auto excluded = excluded_body_pairs();
  ASSERT_EQ(m->nexclude, static_cast<int>(excluded.size()));
  std::set<Pair> in_model;
  for (int i = 0; i < m->nexclude; ++i) {
    const int signature = m->exclude_signature[i];  // (body1 + 1) << 16 + body2 + 1
    in_model.insert(ordered(humanoid_->joint_of_body((signature >> 16) - 1),
                            humanoid_->joint_of_body((signature & 0xFFFF) - 1)));
  }
  for (const auto& [a, b] : excluded) EXPECT_TRUE(in_model.count(ordered(a, b))) << a << "-" << b;
  // Every volume can touch every other: one contype/conaffinity bit shared by all.
  for (int g = 0; g < m->ngeom; ++g) {
    EXPECT_EQ(m->geom_contype[g], 1);
    EXPECT_EQ(m->geom_conaffinity[g], 1);
  }
}

TEST_F(Contacts, RestPoseHasNoSelfContactThoughNeighboursOverlap) {
  const int nq = humanoid_->model()->nq;
  std::vector<double> rest(humanoid_->model()->qpos0, humanoid_->model()->qpos0 + nq);
  auto d = humanoid_->make_data();
  EXPECT_TRUE(pairs(humanoid_->model(), d.get(), rest).empty());
  // Without the filters, neighbours meeting at their joint do touch.
  const auto unfiltered = pairs(no_filters_->model.get(), no_filters_->data.get(), rest);
  int adjacent_pairs = 0;
  for (const Pair& p : unfiltered) adjacent_pairs += adjacent(p);
  EXPECT_GE(adjacent_pairs, 20);  // of 23 parent-child pairs
  // The neck and the collars overlap in the rest pose: why they are excluded.
  const auto no_excludes = pairs(no_excludes_->model.get(), no_excludes_->data.get(), rest);
  EXPECT_TRUE(no_excludes.count(ordered(kNeck, kLeftCollar)));
  EXPECT_TRUE(no_excludes.count(ordered(kNeck, kRightCollar)));
}

constexpr double kSpread = 2.2;  // rad; wider folds overflow the contact buffer (nconmax)

// Random poses (every hinge anywhere in -2.2..2.2 rad, which folds the body into itself): the real
// model reports exactly the variant's contacts minus the excluded pairs and never a parent-
// child pair, while each excluded pair and every parent-child pair does overlap somewhere.
TEST_F(Contacts, RandomPosesCollideAllButAdjacentAndExcludedPairs) {
  const mjModel* m = humanoid_->model();
  auto d = humanoid_->make_data();
  std::set<Pair> excluded;
  for (const auto& [a, b] : excluded_body_pairs()) excluded.insert(ordered(a, b));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-kSpread, kSpread);
  std::set<Pair> seen_real, seen_no_excludes, seen_no_filters;
  std::vector<double> qpos(m->qpos0, m->qpos0 + m->nq);
  int used = 0;
  for (int sample = 0; sample < 3000; ++sample) {
    for (int q = 7; q < m->nq; ++q) qpos[q] = angle(rng);
    bool full[3];
    const auto real = pairs(m, d.get(), qpos, &full[0]);
    const auto no_excludes =
        pairs(no_excludes_->model.get(), no_excludes_->data.get(), qpos, &full[1]);
    const auto no_filters =
        pairs(no_filters_->model.get(), no_filters_->data.get(), qpos, &full[2]);
    if (full[0] || full[1] || full[2]) continue;  // a body folded into a knot: skip
    ++used;
    for (const Pair& p : real) {
      EXPECT_FALSE(adjacent(p)) << kJointNames[p.first] << "-" << kJointNames[p.second];
      EXPECT_FALSE(excluded.count(p)) << kJointNames[p.first] << "-" << kJointNames[p.second];
    }
    std::set<Pair> expected;
    for (const Pair& p : no_excludes)
      if (!excluded.count(p)) expected.insert(p);
    ASSERT_EQ(real, expected) << "sample " << sample;
    seen_real.insert(real.begin(), real.end());
    seen_no_excludes.insert(no_excludes.begin(), no_excludes.end());
    seen_no_filters.insert(no_filters.begin(), no_filters.end());
  }
  for (const Pair& p : excluded)
    EXPECT_TRUE(seen_no_excludes.count(p))
        << "excluded pair never overlaps: " << kJointNames[p.first] << "-" << kJointNames[p.second];
  for (int j = 1; j < kNumJoints; ++j)
    EXPECT_TRUE(seen_no_filters.count(ordered(kParents[j], j))) << kJointNames[j];
  // Non-adjacent parts do collide: limbs with the trunk, with each other, with the head.
  for (const Pair& p : {ordered(kLeftElbow, kSpine2), ordered(kLeftKnee, kRightKnee),
                        ordered(kRightWrist, kHead), ordered(kLeftAnkle, kRightAnkle),
                        ordered(kLeftHip, kRightHip), ordered(kRightHand, kPelvis)})
    EXPECT_TRUE(seen_real.count(p)) << kJointNames[p.first] << "-" << kJointNames[p.second];
  EXPECT_GT(seen_real.size(), 100u);
  EXPECT_GT(used, 2500);
}

// The experiment's self-contact margin (HumanoidConfig::self_contact_margin_m): the parts meet
// through explicit pairs with that margin, exactly the pairs the default model lets collide;
// the floor keeps no margin; a pair is reported before its volumes touch.
TEST_F(Contacts, ASelfContactMarginMakesPairsMeetApartAndLeavesTheFloorAlone) {
  constexpr double kMargin = 0.03;
  HumanoidConfig config;
  config.self_contact_margin_m = kMargin;
  auto margin = make_humanoid(make_skeleton(1.70), config);
  ASSERT_TRUE(margin.has_value()) << margin.error().message;
  const mjModel* m = (*margin)->model();
  std::set<Pair> excluded;
  for (const auto& [a, b] : excluded_body_pairs()) excluded.insert(ordered(a, b));
  for (int j = 1; j < kNumJoints; ++j) excluded.insert(ordered(kParents[j], j));
  ASSERT_EQ(m->npair, kNumJoints * (kNumJoints - 1) / 2 - static_cast<int>(excluded.size()));
  for (int i = 0; i < m->npair; ++i) {
    const Pair p = ordered(humanoid_->joint_of_geom(m->pair_geom1[i]), humanoid_->joint_of_geom(m->pair_geom2[i]));
    EXPECT_FALSE(excluded.count(p)) << kJointNames[p.first] << "-" << kJointNames[p.second];
    EXPECT_DOUBLE_EQ(m->pair_margin[i], kMargin);
  }
  for (int g = 0; g < m->ngeom; ++g) {
    EXPECT_EQ(m->geom_margin[g], 0.0);
    // Only the pairs make parts meet: the body geoms no longer collide with each other by
    // contype/conaffinity (which would add margin-free contacts), only with the floor.
    if (humanoid_->joint_of_geom(g) >= 0) {
      EXPECT_EQ(m->geom_conaffinity[g], 2) << g;
    }
  }

  auto d = (*margin)->make_data();
  auto real = humanoid_->make_data();
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> angle(-1.2, 1.2);
  std::vector<double> qpos(m->qpos0, m->qpos0 + m->nq);
  int apart = 0;
  for (int sample = 0; sample < 300; ++sample) {
    for (int q = 7; q < m->nq; ++q) qpos[q] = angle(rng);
    bool full[2];
    const auto touching = pairs(humanoid_->model(), real.get(), qpos, &full[0]);
    const auto near = pairs(m, d.get(), qpos, &full[1]);
    if (full[0] || full[1]) continue;
    for (const Pair& p : touching) EXPECT_TRUE(near.count(p)) << kJointNames[p.first] << "-" << kJointNames[p.second];
    for (int i = 0; i < d->ncon; ++i) {
      const bool floor = d->contact[i].geom1 == 0 || d->contact[i].geom2 == 0;
      EXPECT_LE(d->contact[i].dist, floor ? 1e-9 : kMargin + 1e-9);
      apart += !floor && d->contact[i].dist > 0;
    }
  }
  EXPECT_GT(apart, 50);  // pairs within the margin but not touching
}

}  // namespace
}  // namespace dancerl::physics
