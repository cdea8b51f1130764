#include "clutterfly/flatness/flat_outputs.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace clutterfly::flatness {

FlatOutputs HoverOutputs(const Eigen::Vector3d& position, double yaw) {
  FlatOutputs f;
  f.position = position;
  f.yaw = yaw;
  return f;
}

FlatOutputSampler::FlatOutputSampler(const trajectory::PiecewisePolynomial& trajectory) {
  if (trajectory.empty()) throw std::invalid_argument("FlatOutputSampler: empty trajectory");
  if (trajectory.dim() < 3) {
    throw std::invalid_argument("FlatOutputSampler: trajectory has " +
                                std::to_string(trajectory.dim()) +
                                " outputs, expected 3 (x, y, z) or 4 (x, y, z, yaw)");
  }
  dim_ = std::min(trajectory.dim(), 4);
  double start = 0.0;
  for (int j = 0; j < trajectory.num_pieces(); ++j) {
    starts_.push_back(start);
    durations_.push_back(trajectory.duration(j));
    coefficients_.push_back(trajectory.MonomialCoefficients(j).leftCols(dim_));
    start += trajectory.duration(j);
  }
  total_duration_ = start;
}

FlatOutputs FlatOutputSampler::At(double t) const {
  // Hold the end points with zero derivatives outside the trajectory.
  const bool before = t < 0.0;
  const bool after = t > total_duration_;
  const double tc = std::clamp(t, 0.0, total_duration_);
  auto it = std::upper_bound(starts_.begin(), starts_.end(), tc);
  int j = static_cast<int>(it - starts_.begin()) - 1;
  j = std::clamp(j, 0, static_cast<int>(starts_.size()) - 1);
  const double tau = std::clamp(tc - starts_[j], 0.0, durations_[j]);
  const Eigen::MatrixXd& C = coefficients_[j];
  const int n = static_cast<int>(C.rows());  // d + 1
  // derivs(k, col): k-th derivative, Horner on the differentiated coefficients.
  Eigen::Matrix<double, 5, 4> derivs = Eigen::Matrix<double, 5, 4>::Zero();
  for (int k = 0; k <= 4 && k < n; ++k) {
    for (int col = 0; col < dim_; ++col) {
      double acc = 0.0;
      for (int i = n - 1; i >= k; --i) {
        double falling = 1.0;  // i (i-1) ... (i-k+1)
        for (int m = 0; m < k; ++m) falling *= static_cast<double>(i - m);
        acc = acc * tau + falling * C(i, col);
      }
      derivs(k, col) = acc;
    }
  }
  FlatOutputs f;
  f.position = derivs.row(0).head<3>().transpose();
  f.yaw = dim_ >= 4 ? derivs(0, 3) : 0.0;
  if (before || after) return f;
  f.velocity = derivs.row(1).head<3>().transpose();
  f.acceleration = derivs.row(2).head<3>().transpose();
  f.jerk = derivs.row(3).head<3>().transpose();
  f.snap = derivs.row(4).head<3>().transpose();
  if (dim_ >= 4) {
    f.yaw_rate = derivs(1, 3);
    f.yaw_acceleration = derivs(2, 3);
  }
  return f;
}

}  // namespace clutterfly::flatness
