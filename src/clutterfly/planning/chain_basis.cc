#include "clutterfly/planning/chain_basis.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace clutterfly::planning {

ChainBasis::ChainBasis(int num_pieces, int degree, int continuity_order,
                       const std::vector<double>& durations)
    : num_pieces_(num_pieces), degree_(degree), continuity_order_(continuity_order) {
  if (num_pieces < 1) {
    throw std::invalid_argument("ChainBasis: num_pieces must be >= 1, got " + std::to_string(num_pieces));
  }
  if (degree < 1) {
    throw std::invalid_argument("ChainBasis: degree must be >= 1, got " + std::to_string(degree));
  }
  if (continuity_order < 0 || continuity_order > degree - 1) {
    throw std::invalid_argument("ChainBasis: continuity_order must be in [0, degree-1] = [0, " +
                                std::to_string(degree - 1) + "], got " +
                                std::to_string(continuity_order));
  }
  if (!durations.empty() && static_cast<int>(durations.size()) != num_pieces) {
    throw std::invalid_argument("ChainBasis: durations must be empty or have num_pieces = " +
                                std::to_string(num_pieces) + " entries, got " +
                                std::to_string(durations.size()));
  }
  for (size_t j = 0; j < durations.size(); ++j) {
    if (!(durations[j] > 0.0) || !std::isfinite(durations[j])) {
      throw std::invalid_argument("ChainBasis: durations[" + std::to_string(j) +
                                  "] must be positive and finite, got " +
                                  std::to_string(durations[j]));
    }
  }
  // Knot values t_0..t_N: the integers (unit intervals) or the cumulative durations.
  std::vector<double> breaks(static_cast<size_t>(num_pieces) + 1);
  for (int j = 0; j <= num_pieces; ++j) {
    breaks[j] = durations.empty() ? static_cast<double>(j) : (j == 0 ? 0.0 : breaks[j - 1] + durations[j - 1]);
  }
  const int d = degree;
  const int mu = d - continuity_order;  // interior knot multiplicity
  num_coefficients_ = (d + 1) + (num_pieces - 1) * mu;
  std::vector<double> knots;
  for (int i = 0; i <= d; ++i) knots.push_back(0.0);
  for (int j = 1; j < num_pieces; ++j) {
    for (int i = 0; i < mu; ++i) knots.push_back(breaks[j]);
  }
  for (int i = 0; i <= d; ++i) knots.push_back(breaks[num_pieces]);
  // Rows: current control points as combinations of the original coefficients.
  Eigen::MatrixXd P = Eigen::MatrixXd::Identity(num_coefficients_, num_coefficients_);
  for (int j = 1; j < num_pieces; ++j) {
    for (int ins = 0; ins < d - mu; ++ins) {
      const double u = breaks[j];
      // Span k: the last index with knots[k] <= u.
      int k = 0;
      while (k + 1 < static_cast<int>(knots.size()) && knots[k + 1] <= u) ++k;
      const int rows = static_cast<int>(P.rows());
      Eigen::MatrixXd Q(rows + 1, P.cols());
      for (int i = 0; i <= rows; ++i) {
        if (i <= k - d) {
          Q.row(i) = P.row(i);
        } else if (i >= k + 1) {
          Q.row(i) = P.row(i - 1);
        } else {
          const double alpha = (u - knots[i]) / (knots[i + d] - knots[i]);
          Q.row(i) = alpha * P.row(i) + (1.0 - alpha) * P.row(i - 1);
        }
      }
      knots.insert(knots.begin() + k + 1, u);
      P = std::move(Q);
    }
  }
  // Now every interior knot has multiplicity d: piece j's Bezier points are rows jd..jd+d.
  piece_maps_.resize(num_pieces);
  for (int j = 0; j < num_pieces; ++j) {
    const int first = first_coefficient(j);
    piece_maps_[j] = P.block(j * d, first, d + 1, d + 1);
    // Locality: nothing outside the window (exact zeros by construction of the insertion).
    const double outside = (P.block(j * d, 0, d + 1, P.cols()).cwiseAbs().sum() -
                            piece_maps_[j].cwiseAbs().sum());
    if (std::abs(outside) > 1e-9) {
      throw std::logic_error("ChainBasis: internal error, piece " + std::to_string(j) +
                             " depends on coefficients outside its window");
    }
  }
}

}  // namespace clutterfly::planning
