#pragma once
// EDGE's pre-training loss (docs/method.md; EDGE's GaussianDiffusion.p_losses) and its
// gradient with respect to the network's prediction x0_hat:
//   L = 0.636 L_recon + 2.964 L_vel + 0.646 L_FK + 10.942 L_foot
//   L_recon  mean over all S*F*151 values of (x0_hat - x0)^2               (normalized)
//   L_vel    mean over S*(F-1)*147 of the squared error of frame differences of every
//            channel but the 4 contacts                                      (normalized)
//   L_FK     mean over S*F*24*3 of the squared error of the joint positions, m
//   L_foot   mean over S*F*4*3 of the squared velocity (P_{f+1} - P_f, m/frame) of the
//            4 contact joints at the frames f where the predicted contact of that joint
//            is > contact_threshold (0 at the last frame: EDGE's zero-padded velocity)
// The mask of L_foot comes from the prediction itself and passes no gradient (EDGE's
// static_idx is a boolean). p2 loss weights are 1 (EDGE's gamma = 0).
//
// Two deliberate differences from EDGE's code, both following the EDGE paper's wording:
// EDGE runs FK on the *normalized* prediction (its unnormalize calls are commented out) and
// thresholds the normalized contact; here FK and the contact threshold act on the
// prediction denormalized by the training set's min/max (positions in metres, contacts in
// label units 0..1), so L_FK and L_foot are physical quantities. The normalizer's affine
// map is part of the graph: dL/dx' = dL/dx * (max - min) / 2 per channel (0 for a constant
// channel, which denormalizes to its constant).

#include "core/diffusion/frame_kinematics.hpp"
#include "core/motion/normalizer.hpp"
#include "core/nn/tensor.hpp"

namespace dancerl::diffusion {

struct LossConfig {
  double recon_weight = 0.636;
  double velocity_weight = 2.964;
  double fk_weight = 0.646;
  double foot_weight = 10.942;
  double contact_threshold = 0.95;  // on the denormalized predicted contact
};

// The four terms unweighted, and the weighted sum that is minimized.
struct LossTerms {
  double recon = 0;
  double velocity = 0;
  double fk = 0;
  double foot = 0;
  double total = 0;
};

template <class T>
class MotionLoss {
 public:
  struct Workspace {
    nn::Matrix<T> prediction;  // (S*F x 151) denormalized
    nn::Matrix<T> target;      // (S*F x 151) denormalized
    typename FrameKinematics<T>::Workspace fk_prediction;
    typename FrameKinematics<T>::Workspace fk_target;
    nn::Matrix<T> error;           // (S*F x 151) prediction - target, normalized
    nn::Matrix<T> position_error;  // (S*F x 72)
    nn::Matrix<T> d_positions;     // (S*F x 72)
  };

  MotionLoss(const motion::MinMaxNormalizer& normalizer, const motion::Skeleton& skeleton,
             const LossConfig& config = {});

  const LossConfig& config() const { return config_; }

  // prediction and target (S*F x 151) are normalized frames of S sequences of `frames`
  // frames. Returns the loss; with d_prediction non-null, writes dL/dprediction there
  // (S*F x 151).
  LossTerms evaluate(const nn::Matrix<T>& prediction, const nn::Matrix<T>& target, Index frames,
                     nn::Matrix<T>* d_prediction, Workspace& ws) const;

 private:
  LossConfig config_;
  FrameKinematics<T> kinematics_;
  nn::RowVector<T> scale_;   // (151) denormalized = normalized * scale + offset
  nn::RowVector<T> offset_;  // (151)
};

}  // namespace dancerl::diffusion
