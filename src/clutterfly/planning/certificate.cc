#include "clutterfly/planning/certificate.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace clutterfly::planning {
namespace {

constexpr double kUnit = std::numeric_limits<double>::epsilon() / 2;

/** Rigorous lower bound of the polynomial with Bernstein coefficients c on its interval:
min(c) if that is enough, else the smaller of the bounds of the two halves (de Casteljau).
`err` is the absolute error already in c; every subdivision level adds at most
(degree) * u * max|c| (each average (x + y) / 2 is exact up to one rounding). Stops early once
the bound reaches `target`, or returns an upper estimate (a point value) if a value below
target - err is found. */
double LowerBound(const Eigen::VectorXd& c, double err, double target, int depth) {
  const int d = static_cast<int>(c.size()) - 1;
  const double lo = c.minCoeff() - err;
  if (lo >= target || depth == 0) return lo;
  // The end coefficients are values of the polynomial: a violation there is real.
  const double end = std::min(c[0], c[d]) + err;
  if (end < target) return std::min(c[0], c[d]) - err;
  Eigen::VectorXd left(d + 1), right(d + 1), w = c;
  for (int k = 0; k <= d; ++k) {
    left[k] = w[0];
    right[d - k] = w[d - k];
    for (int i = 0; i < d - k; ++i) w[i] = 0.5 * (w[i] + w[i + 1]);
  }
  const double next_err = err + (d + 1) * 2 * kUnit * c.cwiseAbs().maxCoeff();
  const double a = LowerBound(left, next_err, target, depth - 1);
  if (a < target) return a;
  return std::min(a, LowerBound(right, next_err, target, depth - 1));
}

}  // namespace

CertificateReport CertifyContainment(const trajectory::PiecewisePolynomial& trajectory,
                                     const std::vector<int>& region_of_piece,
                                     const std::vector<geometry::HPolytope>& regions,
                                     const CertificateOptions& options) {
  if (static_cast<int>(region_of_piece.size()) != trajectory.num_pieces()) {
    throw std::invalid_argument("CertifyContainment: region_of_piece has " +
                                std::to_string(region_of_piece.size()) + " entries; expected " +
                                std::to_string(trajectory.num_pieces()) + " (one per piece)");
  }
  if (!(options.margin >= 0.0) || options.max_depth < 0) {
    throw std::invalid_argument("CertifyContainment: options.margin must be >= 0 and "
                                "options.max_depth >= 0");
  }
  if (trajectory.num_pieces() > 0 && trajectory.dim() < 3) {
    throw std::invalid_argument("CertifyContainment: the trajectory has " +
                                std::to_string(trajectory.dim()) + " outputs; expected >= 3");
  }
  CertificateReport report;
  report.valid = true;
  report.min_margin = std::numeric_limits<double>::infinity();
  for (int j = 0; j < trajectory.num_pieces(); ++j) {
    const int r = region_of_piece[j];
    if (r < 0 || r >= static_cast<int>(regions.size())) {
      throw std::invalid_argument("CertifyContainment: region_of_piece[" + std::to_string(j) +
                                  "] is " + std::to_string(r) + "; expected 0.." +
                                  std::to_string(regions.size() - 1));
    }
    const Eigen::MatrixXd& P = trajectory.control_points(j);
    const geometry::HPolytope& R = regions[r];
    PieceCertificate pc;
    pc.piece = j;
    pc.region = r;
    pc.min_margin = std::numeric_limits<double>::infinity();
    for (int f = 0; f < R.num_faces(); ++f) {
      const Eigen::Vector3d a = R.A().row(f).transpose();
      const double b = R.b()[f];
      // Bernstein coefficients of b - a.p(s) are b - a.P_i (affine invariance).
      Eigen::VectorXd c(P.rows());
      double scale = 0.0;
      for (int i = 0; i < P.rows(); ++i) {
        const Eigen::Vector3d x = P.row(i).head<3>().transpose();
        c[i] = b - a.dot(x);
        scale = std::max(scale, std::abs(b) + a.cwiseAbs().dot(x.cwiseAbs()));
      }
      const double err = 5 * kUnit * scale;  // 3 products, 3 sums, one subtraction
      const double lb = LowerBound(c, err, options.margin, options.max_depth);
      if (lb < pc.min_margin) {
        pc.min_margin = lb;
        pc.face = f;
      }
    }
    pc.certified = pc.min_margin >= options.margin;
    report.valid = report.valid && pc.certified;
    report.min_margin = std::min(report.min_margin, pc.min_margin);
    if (!pc.certified && report.message.empty()) {
      report.message = "piece " + std::to_string(j) + " leaves region " + std::to_string(r) +
                       " through face " + std::to_string(pc.face) + " (bound " +
                       std::to_string(pc.min_margin) + " m)";
    }
    report.pieces.push_back(pc);
  }
  return report;
}

}  // namespace clutterfly::planning
