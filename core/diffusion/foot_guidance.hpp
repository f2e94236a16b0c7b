#pragma once
// The foot-ground guidance and the contact hold of the method's published version, applied
// while and after sampling (both off unless asked for).
//
// Guidance (at every denoising step): with x0 the step's clamped prediction, denormalized to
// EDGE frames, and the model's own contact labels c_j (the frame's first 4 channels, joints
// L_Ankle, R_Ankle, L_Foot, R_Foot), the guidance energy of a window is
//   G(x0) = sum_f sum_{j : c_j[f] > threshold} (h_j[f] - h*_j)^2
// with h_j the joint's height from forward kinematics (frame_kinematics.hpp) and h*_j the
// height it has when the foot stands flat on the floor (the skeleton's rest pose: the soles at
// z = 0, so the ankle 0.039 H and the foot 0.013 H above it). Only frames where the model says
// a foot is down pull on it: a jump has no label down and keeps its flight. The prediction
// moves down the gradient in the model's (normalized) space,
//   dx0 = -w dG/dx0 = -w (dG/dframe) * (max - min) / 2    (the normalizer's chain rule),
// root and rotation channels alike, and the step's DDIM mean follows it:
//   mean' = c_x0 (x0 + dx0) + c_xt x_t = mean + c_x0 dx0,
// the "steered predicted mean" of the method. The sampler adds c_x0 dx0 to the mean and keeps
// that shift with the chain (Chain::mean_shifts), so the chain's policy is
//   p(x_prev | x_t) = N(mean_theta(x_t) + shift, sigma^2 I)
// and its log-probability is exact: the learner replays it with the stored shift (the shift
// is data, as x_prev is; its own dependence on the weights, through the labels and heights of
// x0, is not differentiated: the gradient is that of the Gaussian the sample was drawn from
// with the shift held at its value).
//
// Contact hold (after sampling, on the decoded dance): while a side's predicted contact lasts
// (the label of its foot or ankle above the threshold on two consecutive frames), its foot
// joint is held still horizontally by moving the root: the root's x, y get the opposite of
// the supporting feet's mean horizontal step, eased over a few frames (kHoldEaseFrames) and
// accumulated, so the rest of the dance is carried along without a jump in position or in
// velocity. No skating inside a hold, a little near its ends; the height is the guidance's to
// fix.

#include <Eigen/Core>
#include <array>

#include "core/common/error.hpp"
#include "core/diffusion/frame_kinematics.hpp"
#include "core/motion/motion.hpp"
#include "core/motion/normalizer.hpp"
#include "core/motion/skeleton.hpp"
#include "core/nn/tensor.hpp"

namespace dancerl::diffusion {

// The guidance weight w is refused outside [0, kMaxFootGuidance]. In metres a step moves the
// root height by -w ((max - min) / 2)^2 dG/dz, dG/dz = 2 sum (h_j - h*_j) over the n joints
// down: w = 1 / (2 n ((max - min) / 2)^2) would land them in one step, twice that overshoots
// by as much; what that is depends on the model's normalizer (its root-height range).
inline constexpr double kMaxFootGuidance = 10.0;

struct FootGuidanceConfig {
  double weight = 0.0;              // w; 0: no guidance
  double contact_threshold = 0.95;  // a label above it is a foot down (EDGE's foot loss: 0.95)
  bool operator==(const FootGuidanceConfig&) const = default;
};

// What `generate` and the actors check before they sample: weight in [0, kMaxFootGuidance]
// and the threshold in (0, 1), as one message naming the bad value.
Status check_foot_guidance(const FootGuidanceConfig& config);

class FootGuidance {
 public:
  FootGuidance(const motion::Skeleton& skeleton, const motion::MinMaxNormalizer& normalizer,
               const FootGuidanceConfig& config);

  // x0 (rows x 151), normalized and clamped (rows: any number of frames of any windows) ->
  // dx0 (rows x 151), the prediction's step (0 where no foot is down).
  void prediction_step(const nn::Matrix<float>& x0, nn::Matrix<float>& dx0) const;
  // G(x0) as above, for tests and logs.
  double energy(const nn::Matrix<float>& x0) const;
  // h*_j of the contact joints (m), in kContactJoints order.
  const std::array<double, 4>& standing_heights() const { return standing_; }

 private:
  motion::MinMaxNormalizer normalizer_;
  FootGuidanceConfig config_;
  FrameKinematics<double> kinematics_;
  std::array<double, 4> standing_{};
};

// The contact hold's easing: the standard deviation, in frames, of the Gaussian that spreads
// the root's correction (hold_contacts).
inline constexpr double kHoldEaseFrames = 2.0;

// The contact hold on a decoded dance, in place: contacts (frames x 4) as decode gives them.
void hold_contacts(motion::Motion& dance, const motion::RowMatrixXd& contacts,
                   const motion::Skeleton& skeleton, double threshold = 0.95);

}  // namespace dancerl::diffusion
