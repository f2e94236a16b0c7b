// The Imitator interface, the tracker's header, the rewards and the Scorer name no MuJoCo
// type: code that scores through an Imitator (a learned policy implements it) compiles
// without mujoco.h.
#include "core/physics/imitator.hpp"
#include "core/physics/rewards.hpp"
#include "core/physics/score.hpp"
#include "core/physics/tracking_env_config.hpp"
#include "core/physics/tracking_imitator.hpp"

#ifdef mjVERSION_HEADER
#error \
    "imitator.hpp, tracking_imitator.hpp, rewards.hpp, score.hpp or tracking_env_config.hpp includes mujoco.h"
#endif

#include <gtest/gtest.h>

#include <limits>

namespace dancerl::physics {
namespace {

motion::Motion still(int frames) {
  motion::Motion m;
  m.fps = 30;
  m.root_position = motion::RowMatrixXd::Zero(frames, 3);
  m.root_position.col(2).setConstant(0.95);
  m.local_rotation = motion::RowMatrixXd::Zero(frames, 3 * motion::kNumJoints);
  return m;
}

// An imitator that returns the reference as imitated, failed from `failed_from` on.
class EchoImitator final : public Imitator {
 public:
  explicit EchoImitator(int failed_from) : failed_from_(failed_from) {}
  Result<Imitation> imitate(const motion::Motion& reference) const override {
    if (auto ok = check_motion(reference, "reference"); !ok) return std::unexpected(ok.error());
    Imitation out;
    out.imitated = reference;
    out.residual_wrench = motion::RowMatrixXd::Zero(reference.frames(), 6);
    out.body_distance_m.assign(reference.frames(), 0.0);
    out.self_contact_force_bw.assign(reference.frames(), 0.0);
    out.body_weight_n = 637;
    out.failed = failed_from_ >= 0;
    out.first_failed_frame = failed_from_;
    out.failure = out.failed ? Failure::kFell : Failure::kNone;
    return out;
  }

 private:
  int failed_from_;
};

// Eq. 1 through the interface: a perfect imitation without residual force scores
// sum w + w_r = 1.1 per frame, and frames from the first failed one on score 0.
TEST(ImitatorInterface, RewardsSeeOnlyTheImitation) {
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  const motion::Motion reference = still(4);
  const EchoImitator perfect(-1), falls(1);
  const Imitator& a = perfect;
  const Imitator& b = falls;
  auto whole = policy_reward(reference, *a.imitate(reference), skeleton);
  ASSERT_TRUE(whole) << whole.error().message;
  EXPECT_NEAR(whole->total, 1.1, 1e-12);
  auto fell = policy_reward(reference, *b.imitate(reference), skeleton);
  ASSERT_TRUE(fell) << fell.error().message;
  EXPECT_NEAR(fell->total, 1.1 / 4, 1e-12);
  EXPECT_STREQ(failure_name(Failure::kFell), "fell");
}

TEST(ImitatorInterface, BadReferenceIsAnErrorNamingIt) {
  motion::Motion bad = still(3);
  bad.local_rotation(2, 5) = std::numeric_limits<double>::quiet_NaN();
  const EchoImitator imitator(-1);
  auto result = static_cast<const Imitator&>(imitator).imitate(bad);
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().message, "reference: non-finite value (NaN or inf) in frame 2");
  EXPECT_FALSE(check_motion(still(0)));
}

}  // namespace
}  // namespace dancerl::physics
