#pragma once
/** @file
Certificate of containment, independent of the optimizer: for every piece and every face of
its region, a rigorous lower bound on the face polynomial b - a.p(s) over s in [0, 1], from its
Bernstein coefficients (which bound the polynomial: convex hull property) refined by de
Casteljau subdivision, with an explicit floating-point error allowance. */

#include <string>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::planning {

struct CertificateOptions {
  /** Every face polynomial must stay at least this far (metres) inside; >= 0. */
  double margin{0.0};
  /** Subdivision depth limit (intervals of width 2^-depth). */
  int max_depth{40};
};

struct PieceCertificate {
  int piece{0};
  int region{0};
  /** Proven lower bound (metres) of min over faces and s of b - a.p(s), floating-point error
  already subtracted. */
  double min_margin{0.0};
  /** Face attaining it. */
  int face{0};
  bool certified{false};
};

struct CertificateReport {
  /** True only if every piece is certified. */
  bool valid{false};
  std::vector<PieceCertificate> pieces;
  double min_margin{0.0};
  std::string message;
};

/** Certifies that piece j of `trajectory` (first three outputs, Bernstein form) stays inside
regions[region_of_piece[j]].
@throws std::invalid_argument if region_of_piece has the wrong size or an index is out of range,
or if options are invalid. */
[[nodiscard]] CertificateReport CertifyContainment(
    const trajectory::PiecewisePolynomial& trajectory, const std::vector<int>& region_of_piece,
    const std::vector<geometry::HPolytope>& regions, const CertificateOptions& options = {});

}  // namespace clutterfly::planning
