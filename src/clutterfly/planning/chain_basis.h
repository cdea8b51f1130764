#pragma once
/** @file
Parametrization of a chain of N polynomial pieces of degree d on unit intervals (or on
intervals of lengths T_0..T_{N-1}) with continuity of derivatives 0..r at the breakpoints, by
clamped B-spline coefficients (knots 0 and N of multiplicity d+1, interior knots 1..N-1 of
multiplicity d-r; with lengths, the knots are the cumulative sums t_j = T_0 + ... + T_{j-1}).
The Bezier control points of the spline on [t_j, t_{j+1}] are those of p_j(s),
s = (t - t_j) / T_j, so continuity holds in the knot variable t. Every continuity condition
then holds by construction, the basis is local (piece j depends on d+1 consecutive
coefficients) and uniformly well conditioned, and the Bernstein control points of each piece
follow by knot insertion (Boehm) up to multiplicity d. The Bernstein cost matrices and derivative
rows live in trajectory/bernstein.h. */

#include <vector>

#include <Eigen/Core>

namespace clutterfly::planning {

/** See the file comment. */
class ChainBasis {
 public:
  /** `durations` (interval lengths, empty for unit intervals: the integer knots 0..N exactly).
  @throws std::invalid_argument unless num_pieces >= 1, degree >= 1,
  0 <= continuity_order <= degree - 1 and durations is empty or has num_pieces positive finite
  entries. */
  ChainBasis(int num_pieces, int degree, int continuity_order,
             const std::vector<double>& durations = {});

  int num_pieces() const { return num_pieces_; }
  int degree() const { return degree_; }
  int continuity_order() const { return continuity_order_; }
  /** Number of B-spline coefficients per output: (d+1) + (N-1)(d-r). */
  int num_coefficients() const { return num_coefficients_; }
  /** Piece j depends on coefficients first_coefficient(j) .. first_coefficient(j) + d. */
  int first_coefficient(int piece) const { return piece * (degree_ - continuity_order_); }
  /** (d+1) x (d+1): Bernstein control points of piece j = piece_map(j) * local coefficients. */
  const Eigen::MatrixXd& piece_map(int piece) const { return piece_maps_.at(piece); }

 private:
  int num_pieces_;
  int degree_;
  int continuity_order_;
  int num_coefficients_;
  std::vector<Eigen::MatrixXd> piece_maps_;
};

}  // namespace clutterfly::planning
