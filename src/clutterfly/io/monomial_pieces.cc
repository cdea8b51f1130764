#include "clutterfly/io/monomial_pieces.h"

#include <stdexcept>
#include <string>

#include "clutterfly/trajectory/bernstein.h"

namespace clutterfly::io {

using trajectory::PiecewisePolynomial;

FirmwarePieces ToFirmwarePieces(const PiecewisePolynomial& trajectory, std::string_view format) {
  const std::string name(format);
  if (trajectory.empty()) {
    throw std::invalid_argument(name + ": the trajectory has no pieces, expected at least one");
  }
  if (trajectory.dim() != 3 && trajectory.dim() != 4) {
    throw std::invalid_argument(name + ": the trajectory has " + std::to_string(trajectory.dim()) +
                                " outputs, expected 3 (x, y, z) or 4 (x, y, z, yaw)");
  }
  if (trajectory.degree() > kFirmwareCoefficients - 1) {
    throw std::invalid_argument(
        name + ": the trajectory has degree " + std::to_string(trajectory.degree()) +
        ", but the format holds at most 8 coefficients per output (degree 7); plan with degree <= 7");
  }
  // In the monomial basis, raising the degree is exact: the higher powers get zero.
  const PiecewisePolynomial full = trajectory.WithYaw();
  FirmwarePieces out;
  out.durations = full.durations();
  out.coefficients.reserve(full.num_pieces());
  for (int j = 0; j < full.num_pieces(); ++j) {
    const Eigen::MatrixXd m = full.MonomialCoefficients(j);
    FirmwareCoefficients c = FirmwareCoefficients::Zero();
    c.topRows(m.rows()) = m.leftCols(4);
    out.coefficients.push_back(c);
  }
  return out;
}

PiecewisePolynomial FromFirmwarePieces(const FirmwarePieces& pieces) {
  std::vector<Eigen::MatrixXd> coefficients(pieces.coefficients.begin(), pieces.coefficients.end());
  return PiecewisePolynomial::FromMonomial(pieces.durations, coefficients);
}

PiecewisePolynomial SplitPiecesInHalf(const PiecewisePolynomial& trajectory) {
  std::vector<double> durations;
  std::vector<Eigen::MatrixXd> points;
  for (int j = 0; j < trajectory.num_pieces(); ++j) {
    trajectory::BernsteinSplit halves = trajectory::SplitBernstein(trajectory.control_points(j), 0.5);
    durations.push_back(0.5 * trajectory.duration(j));
    durations.push_back(0.5 * trajectory.duration(j));
    points.push_back(std::move(halves.left));
    points.push_back(std::move(halves.right));
  }
  return PiecewisePolynomial(std::move(durations), std::move(points));
}

PiecewisePolynomial SlicePieces(const PiecewisePolynomial& trajectory, int first, int count) {
  if (count <= 0 || first < 0 || first + count > trajectory.num_pieces()) {
    throw std::invalid_argument("SlicePieces: pieces [" + std::to_string(first) + ", " +
                                std::to_string(first + count) + ") are not inside the trajectory's " +
                                std::to_string(trajectory.num_pieces()) +
                                " pieces, expected a non-empty range within them");
  }
  std::vector<double> durations(trajectory.durations().begin() + first,
                                trajectory.durations().begin() + first + count);
  std::vector<Eigen::MatrixXd> points(trajectory.all_control_points().begin() + first,
                                      trajectory.all_control_points().begin() + first + count);
  return PiecewisePolynomial(std::move(durations), std::move(points));
}

}  // namespace clutterfly::io
