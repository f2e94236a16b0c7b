#include "core/control/amp_features.hpp"

#include <cmath>

namespace dancerl::control {

Eigen::Quaterniond inverse_heading(const Eigen::Quaterniond& root_rotation) {
  const Eigen::Vector3d x = root_rotation * Eigen::Vector3d::UnitX();
  const double heading = std::atan2(x.y(), x.x());
  return Eigen::Quaterniond(Eigen::AngleAxisd(-heading, Eigen::Vector3d::UnitZ()));
}

void tangent_normal(const Eigen::Quaterniond& q, std::span<double, 6> out) {
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  for (int i = 0; i < 3; ++i) {
    out[static_cast<size_t>(i)] = r(i, 0);
    out[static_cast<size_t>(3 + i)] = r(i, 2);
  }
}

std::vector<double> amp_features(const AmpFrame& f) {
  const Eigen::Quaterniond h = inverse_heading(f.root_rotation);
  std::vector<double> out;
  out.reserve(
      static_cast<size_t>(amp_feature_count(static_cast<nn::Index>(f.joint_rotations.size()),
                                            static_cast<nn::Index>(f.joint_velocities.size()),
                                            static_cast<nn::Index>(f.end_effectors.size()))));
  auto push3 = [&](const Eigen::Vector3d& v) { out.insert(out.end(), {v.x(), v.y(), v.z()}); };
  auto push_rotation = [&](const Eigen::Quaterniond& q) {
    double tn[6];
    tangent_normal(q, std::span<double, 6>(tn));
    out.insert(out.end(), tn, tn + 6);
  };
  out.push_back(f.root_position.z());
  push_rotation(h * f.root_rotation);
  push3(h * f.root_linear_velocity);
  push3(h * f.root_angular_velocity);
  for (const Eigen::Quaterniond& q : f.joint_rotations) push_rotation(q);
  out.insert(out.end(), f.joint_velocities.begin(), f.joint_velocities.end());
  for (const Eigen::Vector3d& p : f.end_effectors) push3(h * (p - f.root_position));
  return out;
}

template <class T>
nn::Matrix<T> transition_features(std::span<const AmpFrame> frames) {
  if (frames.size() < 2) return nn::Matrix<T>(0, 0);
  std::vector<std::vector<double>> phi;
  phi.reserve(frames.size());
  for (const AmpFrame& f : frames) phi.push_back(amp_features(f));
  const auto width = static_cast<nn::Index>(phi[0].size());
  nn::Matrix<T> x(static_cast<nn::Index>(frames.size() - 1), 2 * width);
  for (size_t t = 0; t + 1 < frames.size(); ++t) {
    DANCERL_NN_CHECK(static_cast<nn::Index>(phi[t + 1].size()) == width,
                     "transition_features: frames of different bodies");
    for (nn::Index j = 0; j < width; ++j) {
      x(static_cast<nn::Index>(t), j) = static_cast<T>(phi[t][static_cast<size_t>(j)]);
      x(static_cast<nn::Index>(t), width + j) = static_cast<T>(phi[t + 1][static_cast<size_t>(j)]);
    }
  }
  return x;
}

template nn::Matrix<float> transition_features<float>(std::span<const AmpFrame>);
template nn::Matrix<double> transition_features<double>(std::span<const AmpFrame>);

}  // namespace dancerl::control
