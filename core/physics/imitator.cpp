#include "core/physics/imitator.hpp"

#include <string>

namespace dancerl::physics {

using namespace motion;

const char* failure_name(Failure failure) {
  switch (failure) {
    case Failure::kNone:
      return "none";
    case Failure::kFell:
      return "fell";
    case Failure::kLeftBehind:
      return "left_behind";
    case Failure::kUnstable:
      return "unstable";
  }
  return "unknown";
}

double Imitation::max_residual_force_bw() const {
  if (residual_wrench.rows() == 0 || body_weight_n <= 0) return 0;
  return residual_wrench.leftCols(3).rowwise().norm().maxCoeff() / body_weight_n;
}

double Imitation::mean_self_contact_force_bw() const {
  if (self_contact_force_bw.empty()) return 0;
  double sum = 0;
  for (const double f : self_contact_force_bw) sum += f;
  return sum / static_cast<double>(self_contact_force_bw.size());
}

double Imitation::mean_residual_force_bw() const {
  if (residual_wrench.rows() == 0 || body_weight_n <= 0) return 0;
  return residual_wrench.leftCols(3).rowwise().norm().mean() / body_weight_n;
}

Status check_motion(const Motion& m, const char* what) {
  const std::string name(what);
  if (m.frames() < 1) return fail(name + ": empty (no frames)");
  if (m.root_position.cols() != 3)
    return fail(name + ": root_position has " + std::to_string(m.root_position.cols()) +
                " columns, expected 3");
  if (m.local_rotation.cols() != 3 * kNumJoints)
    return fail(name + ": local_rotation has " + std::to_string(m.local_rotation.cols()) +
                " columns, expected 72 (24 joints x 3)");
  if (m.local_rotation.rows() != m.root_position.rows())
    return fail(name + ": " + std::to_string(m.root_position.rows()) + " root positions but " +
                std::to_string(m.local_rotation.rows()) + " rotation frames");
  if (!(m.fps > 0 && m.fps <= 1000)) return fail(name + ": frame rate must be in (0, 1000]");
  for (int f = 0; f < m.frames(); ++f)
    if (!m.root_position.row(f).allFinite() || !m.local_rotation.row(f).allFinite())
      return fail(name + ": non-finite value (NaN or inf) in frame " + std::to_string(f));
  return {};
}

}  // namespace dancerl::physics
