#include "core/diffusion/foot_guidance.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/common/number.hpp"
#include "core/motion/fk.hpp"

namespace dancerl::diffusion {

namespace {

// The first 4 channels of an EDGE frame are the contact labels of kContactJoints.
constexpr int kContactChannels = 4;

}  // namespace

Status check_foot_guidance(const FootGuidanceConfig& c) {
  if (!(c.weight >= 0 && c.weight <= kMaxFootGuidance))
    return fail("the foot-ground guidance weight must be within [0, " +
                shortest_number(kMaxFootGuidance) + "], got " + shortest_number(c.weight));
  if (!(c.contact_threshold > 0 && c.contact_threshold < 1))
    return fail("the contact threshold must be within (0, 1), got " +
                shortest_number(c.contact_threshold));
  return {};
}

FootGuidance::FootGuidance(const motion::Skeleton& skeleton,
                           const motion::MinMaxNormalizer& normalizer,
                           const FootGuidanceConfig& config)
    : normalizer_(normalizer), config_(config), kinematics_(skeleton) {
  // Rest-pose heights above the soles: the offsets summed along each joint's chain.
  std::array<double, motion::kNumJoints> z{};
  for (int j = 0; j < motion::kNumJoints; ++j)
    z[static_cast<size_t>(j)] =
        skeleton.offsets(j, 2) +
        (motion::kParents[static_cast<size_t>(j)] < 0
             ? 0.0
             : z[static_cast<size_t>(motion::kParents[static_cast<size_t>(j)])]);
  for (size_t i = 0; i < standing_.size(); ++i)
    standing_[i] = z[static_cast<size_t>(motion::kContactJoints[i])];
}

double FootGuidance::energy(const nn::Matrix<float>& x0) const {
  const motion::RowMatrixXd frames =
      normalizer_.denormalize(motion::RowMatrixXd(x0.cast<double>()));
  typename FrameKinematics<double>::Workspace ws;
  const nn::Matrix<double>& positions = kinematics_.forward(frames, ws);
  double g = 0;
  for (Index f = 0; f < frames.rows(); ++f)
    for (int i = 0; i < kContactChannels; ++i)
      if (frames(f, i) > config_.contact_threshold) {
        const double h = positions(f, 3 * motion::kContactJoints[static_cast<size_t>(i)] + 2) -
                         standing_[static_cast<size_t>(i)];
        g += h * h;
      }
  return g;
}

void FootGuidance::prediction_step(const nn::Matrix<float>& x0, nn::Matrix<float>& dx0) const {
  dx0.setZero(x0.rows(), x0.cols());
  if (config_.weight == 0) return;
  const motion::RowMatrixXd frames =
      normalizer_.denormalize(motion::RowMatrixXd(x0.cast<double>()));
  typename FrameKinematics<double>::Workspace ws;
  const nn::Matrix<double>& positions = kinematics_.forward(frames, ws);
  // dG/dpositions: 2 (h_j - h*_j) on the height of every joint whose label says down.
  nn::Matrix<double> d_positions = nn::Matrix<double>::Zero(frames.rows(), 3 * motion::kNumJoints);
  bool any = false;
  for (Index f = 0; f < frames.rows(); ++f)
    for (int i = 0; i < kContactChannels; ++i)
      if (frames(f, i) > config_.contact_threshold) {
        const int column = 3 * motion::kContactJoints[static_cast<size_t>(i)] + 2;
        d_positions(f, column) = 2 * (positions(f, column) - standing_[static_cast<size_t>(i)]);
        any = true;
      }
  if (!any) return;
  const nn::Matrix<double>& d_frames = kinematics_.backward(d_positions, ws);
  // Into the normalized space: frame = (x + 1) (max - min) / 2 + min, so dG/dx = dG/dframe
  // (max - min) / 2; a constant channel (range below the normalizer's) does not move.
  for (Index c = 0; c < x0.cols(); ++c) {
    const double range = normalizer_.max()(c) - normalizer_.min()(c);
    if (range < motion::MinMaxNormalizer::kConstantRange) continue;
    for (Index f = 0; f < x0.rows(); ++f)
      dx0(f, c) = static_cast<float>(-config_.weight * d_frames(f, c) * 0.5 * range);
  }
}

void hold_contacts(motion::Motion& dance, const motion::RowMatrixXd& contacts,
                   const motion::Skeleton& skeleton, double threshold) {
  const int frames = dance.frames();
  if (frames < 2 || contacts.rows() != frames || contacts.cols() < kContactChannels) return;
  const motion::RowMatrixXd positions = motion::joint_positions(dance, skeleton);  // (frames x 72)
  // Side s (0 left, 1 right): labels of its ankle (channel s) and foot (channel 2 + s), held at
  // its foot joint.
  const std::array<int, 2> foot = {motion::kLeftFoot, motion::kRightFoot};
  auto down = [&](int t, int s) {
    return std::max(contacts(t, s), contacts(t, 2 + s)) > threshold;
  };
  // The correction's per-frame step: the opposite of the held feet's mean horizontal step.
  std::vector<Eigen::Vector2d> step(static_cast<size_t>(frames), Eigen::Vector2d::Zero());
  for (int t = 1; t < frames; ++t) {
    int held = 0;
    for (int s = 0; s < 2; ++s) {
      if (!down(t - 1, s) || !down(t, s)) continue;
      const int c = 3 * foot[static_cast<size_t>(s)];
      step[static_cast<size_t>(t)] -= Eigen::Vector2d(positions(t, c) - positions(t - 1, c),
                                                      positions(t, c + 1) - positions(t - 1, c + 1));
      ++held;
    }
    if (held > 1) step[static_cast<size_t>(t)] /= held;
  }
  // Eased: each step is spread over the frames around it by a Gaussian of kHoldEaseFrames
  // (truncated at 3 sigma, normalized over the frames of the dance, so the whole correction
  // is kept), so the root's velocity ramps in and out over a few frames where a hold starts or
  // ends instead of jumping by the foot's speed (a jump of v in one frame is an acceleration
  // of 30 v; it would become the clip's largest root acceleration, which PFC divides by).
  const int reach = static_cast<int>(std::ceil(3 * kHoldEaseFrames));
  std::vector<double> kernel(static_cast<size_t>(2 * reach + 1));
  for (int d = -reach; d <= reach; ++d)
    kernel[static_cast<size_t>(d + reach)] =
        std::exp(-0.5 * d * d / (kHoldEaseFrames * kHoldEaseFrames));
  std::vector<Eigen::Vector2d> eased(static_cast<size_t>(frames), Eigen::Vector2d::Zero());
  for (int u = 1; u < frames; ++u) {
    if (step[static_cast<size_t>(u)].isZero()) continue;
    const int first = std::max(1, u - reach), last = std::min(frames - 1, u + reach);
    double weight = 0;
    for (int t = first; t <= last; ++t) weight += kernel[static_cast<size_t>(t - u + reach)];
    for (int t = first; t <= last; ++t)
      eased[static_cast<size_t>(t)] +=
          (kernel[static_cast<size_t>(t - u + reach)] / weight) * step[static_cast<size_t>(u)];
  }
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();
  for (int t = 1; t < frames; ++t) {
    offset += eased[static_cast<size_t>(t)];
    dance.root_position(t, 0) += offset.x();
    dance.root_position(t, 1) += offset.y();
  }
}

}  // namespace dancerl::diffusion
