#pragma once
/** @file
Piecewise polynomial trajectories in Bernstein form: the one trajectory type shared by the
planner, the flatness map, the simulator and the exporters. */

#include <vector>

#include <Eigen/Core>

// The Bernstein toolkit and the root finder this type is built on (formerly declared here).
#include "clutterfly/trajectory/bernstein.h"
#include "clutterfly/trajectory/polynomial_roots.h"

namespace clutterfly::trajectory {

/** A trajectory of `dim` outputs (3: x, y, z in metres; 4: x, y, z and yaw in radians) made of
N pieces of equal degree d. Piece j lasts durations[j] seconds and is stored by its Bernstein
control points on normalized time s in [0, 1] (physical local time tau = s * durations[j]):

  p_j(s) = sum_{i=0}^{d} P_{j,i} B_{i,d}(s),  B_{i,d}(s) = C(d,i) s^i (1 - s)^(d-i).

Bernstein form is well conditioned on [0, 1] and its control points bound the piece (convex hull
property), which the planner and the certificate use. Time t is global, in seconds from the
start of the first piece. */
class PiecewisePolynomial {
 public:
  PiecewisePolynomial() = default;

  /** @param durations seconds, each > 0 and finite.
  @param control_points one (d+1) x dim matrix per piece, the same d >= 0 and dim >= 1 for all.
  @throws std::invalid_argument naming the piece if sizes disagree, a duration is not positive or
  a value is not finite. */
  PiecewisePolynomial(std::vector<double> durations, std::vector<Eigen::MatrixXd> control_points);

  /** From monomial coefficients in seconds: coefficients[j] is (d+1) x dim, row k the coefficient
  of tau^k (tau in [0, durations[j]] seconds), as in Crazyswarm CSV files.
  @throws as the main constructor. */
  static PiecewisePolynomial FromMonomial(std::vector<double> durations,
                                          const std::vector<Eigen::MatrixXd>& coefficients);

  int num_pieces() const { return static_cast<int>(durations_.size()); }
  /** Polynomial degree d (0 if empty). */
  int degree() const { return pieces_.empty() ? 0 : static_cast<int>(pieces_[0].rows()) - 1; }
  /** Number of outputs. */
  int dim() const { return pieces_.empty() ? 0 : static_cast<int>(pieces_[0].cols()); }
  bool empty() const { return pieces_.empty(); }

  /** Seconds. */
  double duration(int piece) const { return durations_.at(piece); }
  const std::vector<double>& durations() const { return durations_; }
  double total_duration() const;
  /** Global time at which `piece` starts (seconds). */
  double start_time(int piece) const;

  /** (d+1) x dim Bernstein control points of `piece` on s in [0, 1]. */
  const Eigen::MatrixXd& control_points(int piece) const { return pieces_.at(piece); }
  const std::vector<Eigen::MatrixXd>& all_control_points() const { return pieces_; }

  /** Index of the piece that holds global time t (clamped to [0, total_duration()]). */
  int PieceAt(double t) const;

  /** Value (order 0) or derivative of the given order with respect to physical time (units per
  second^order) at global time t; t is clamped to [0, total_duration()]. At a breakpoint the
  later piece is used. */
  Eigen::VectorXd Evaluate(double t, int derivative_order = 0) const;

  /** As Evaluate(), on piece j at normalized time s in [0, 1]. */
  Eigen::VectorXd EvaluatePiece(int piece, double s, int derivative_order = 0) const;

  /** Convenience: the first three outputs (position, metres) and the fourth (yaw, radians; 0 if
  dim < 4) and their derivatives. */
  Eigen::Vector3d Position(double t, int derivative_order = 0) const;
  double Yaw(double t, int derivative_order = 0) const;

  /** (d+1) x dim monomial coefficients of `piece` in ascending powers of local time in seconds. */
  Eigen::MatrixXd MonomialCoefficients(int piece) const;

  /** Largest jump, over all breakpoints and outputs, of derivatives of order 0..order (each in its
  own physical units). */
  double ContinuityError(int order) const;

  /** All durations multiplied by total/total_duration(): the same path, uniformly faster or
  slower. @throws std::invalid_argument if total is not positive. */
  PiecewisePolynomial ScaledToDuration(double total) const;

  /** Uniformly rescaled so that the peak speed (norm of the first three outputs' velocity) is
  `speed` m/s. @throws std::invalid_argument if speed is not positive or the path never moves. */
  PiecewisePolynomial ScaledToPeakSpeed(double speed) const;

  /** Peak speed in m/s of the first three outputs, by the exact maximum of the squared speed
  polynomial on each piece (roots of its derivative). */
  double PeakSpeed() const;

  /** Same trajectory with degree raised to `new_degree` (>= degree()), exactly. */
  PiecewisePolynomial Elevated(int new_degree) const;

  /** A copy with `dim` raised to 4 by appending a zero yaw output (no-op if dim() >= 4). */
  PiecewisePolynomial WithYaw() const;

 private:
  std::vector<double> durations_;
  std::vector<Eigen::MatrixXd> pieces_;
};

}  // namespace clutterfly::trajectory
