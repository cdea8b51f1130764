#include "clutterfly/planning/safety_certificate.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "clutterfly/sos/interval_sos.h"

namespace clutterfly::planning {
namespace {

// Value of the Bernstein polynomial with coefficients c at s (de Casteljau).
double BernsteinValue(Eigen::VectorXd c, double s) {
  const int n = static_cast<int>(c.size());
  for (int level = 1; level < n; ++level) {
    for (int i = 0; i < n - level; ++i) c[i] = (1 - s) * c[i] + s * c[i + 1];
  }
  return c[0];
}

// Splits Bernstein coefficients on [0, 1] at 1/2 into those of the two halves.
void Split(const Eigen::VectorXd& c, Eigen::VectorXd* left, Eigen::VectorXd* right) {
  const int n = static_cast<int>(c.size());
  Eigen::VectorXd work = c;
  left->resize(n);
  right->resize(n);
  (*left)[0] = work[0];
  (*right)[n - 1] = work[n - 1];
  for (int level = 1; level < n; ++level) {
    for (int i = 0; i < n - level; ++i) work[i] = 0.5 * (work[i] + work[i + 1]);
    (*left)[level] = work[0];
    (*right)[n - 1 - level] = work[n - 1 - level];
  }
}

// Rigorous check that the Bernstein polynomial c on [lo, hi] (a subinterval of the piece) is
// >= -tol: the minimum coefficient bounds it from below (convex hull property). Returns false
// with a witness when a value below -tol is found or the subdivision cannot decide.
bool ProveNonnegative(const Eigen::VectorXd& c, double lo, double hi, double tol, int depth,
                      double* witness_s, double* witness_value) {
  if (c.minCoeff() >= -tol) return true;
  const double mid_value = BernsteinValue(c, 0.5);
  const double ends = std::min(c[0], c[c.size() - 1]);
  if (std::min(mid_value, ends) < -tol) {
    if (mid_value <= ends) {
      *witness_s = 0.5 * (lo + hi);
      *witness_value = mid_value;
    } else {
      *witness_s = c[0] <= c[c.size() - 1] ? lo : hi;
      *witness_value = ends;
    }
    return false;
  }
  if (depth >= 40) {  // undecidable at this resolution: refuse, conservatively
    *witness_s = 0.5 * (lo + hi);
    *witness_value = c.minCoeff();
    return false;
  }
  Eigen::VectorXd left, right;
  Split(c, &left, &right);
  const double mid = 0.5 * (lo + hi);
  return ProveNonnegative(left, lo, mid, tol, depth + 1, witness_s, witness_value) &&
         ProveNonnegative(right, mid, hi, tol, depth + 1, witness_s, witness_value);
}

}  // namespace

SafetyReport CertifyTrajectory(const trajectory::PiecewisePolynomial& trajectory,
                                    const std::vector<int>& piece_regions,
                                    const std::vector<geometry::HPolytope>& regions,
                                    const std::vector<environment::Obstacle>& inflated_obstacles,
                                    const Eigen::AlignedBox3d& bounds,
                                    const SafetyCertificateOptions& options) {
  if (static_cast<int>(piece_regions.size()) != trajectory.num_pieces()) {
    throw std::invalid_argument("CertifyTrajectory: expected one region per piece (" +
                                std::to_string(trajectory.num_pieces()) + "), got " +
                                std::to_string(piece_regions.size()));
  }
  for (size_t j = 0; j < piece_regions.size(); ++j) {
    if (piece_regions[j] < 0 || piece_regions[j] >= static_cast<int>(regions.size())) {
      throw std::invalid_argument("CertifyTrajectory: piece " + std::to_string(j) +
                                  " uses region " + std::to_string(piece_regions[j]) +
                                  "; expected an index in [0, " +
                                  std::to_string(regions.size()) + ")");
    }
  }
  if (trajectory.dim() < 3) {
    throw std::invalid_argument("CertifyTrajectory: expected at least 3 outputs (x, y, z), got " +
                                std::to_string(trajectory.dim()));
  }
  SafetyReport report;
  report.min_face_slack = std::numeric_limits<double>::infinity();
  // 1. Every piece inside its region for all s in [0, 1].
  for (int j = 0; j < trajectory.num_pieces(); ++j) {
    const geometry::HPolytope& region = regions[piece_regions[j]];
    const Eigen::MatrixXd P = trajectory.control_points(j).leftCols(3);
    ++report.pieces_checked;
    for (int f = 0; f < region.num_faces(); ++f) {
      ++report.faces_checked;
      const Eigen::VectorXd q =
          (region.b()[f] - (P * region.A().row(f).transpose()).array()).matrix();
      const sos::IntervalMinimum minimum = sos::ExactMinimumOnUnitInterval(q);
      const double exact = minimum.value;
      const double argmin = minimum.argmin;
      report.min_face_slack = std::min(report.min_face_slack, exact);
      double ws = argmin, wv = exact;
      if (!ProveNonnegative(q, 0.0, 1.0, options.tolerance, 0, &ws, &wv) ||
          exact < -options.tolerance) {
        SafetyViolation v;
        v.kind = "piece-face";
        v.piece = j;
        v.region = piece_regions[j];
        v.face = f;
        v.s = exact < wv ? argmin : ws;
        v.amount = -std::min(exact, wv);
        report.violations.push_back(v);
      }
    }
  }
  // 2. and 3. Every used region disjoint from the inflated obstacles and inside the bounds.
  const std::set<int> used(piece_regions.begin(), piece_regions.end());
  for (int r : used) {
    const geometry::HPolytope& region = regions[r];
    const Eigen::AlignedBox3d region_box = region.BoundingBox();
    for (const environment::Obstacle& o : inflated_obstacles) {
      ++report.region_obstacle_pairs_checked;
      const Eigen::Matrix3Xd& V = o.hull.vertices();
      if (V.cols() > 0) {
        const Eigen::AlignedBox3d box(V.rowwise().minCoeff(), V.rowwise().maxCoeff());
        if (!box.intersects(region_box)) continue;  // separated by an axis plane: disjoint
      }
      if (region.Intersects(o.halfspaces, options.overlap_tolerance)) {
        SafetyViolation v;
        v.kind = "region-obstacle";
        v.region = r;
        v.obstacle = o.name;
        report.violations.push_back(v);
      }
    }
    const Eigen::Vector3d lo = region_box.min() - bounds.min();
    const Eigen::Vector3d hi = bounds.max() - region_box.max();
    const double outside = -std::min(lo.minCoeff(), hi.minCoeff());
    if (outside > options.tolerance) {
      SafetyViolation v;
      v.kind = "region-bounds";
      v.region = r;
      v.amount = outside;
      report.violations.push_back(v);
    }
  }
  report.certified = report.violations.empty();
  std::ostringstream out;
  if (report.certified) {
    out << "certified: " << report.pieces_checked << " pieces, " << report.faces_checked
        << " piece-face pairs (min slack " << report.min_face_slack << " m), "
        << report.region_obstacle_pairs_checked << " region-obstacle pairs";
  } else {
    const SafetyViolation& v = report.violations.front();
    out << "NOT certified (" << report.violations.size() << " violations); first: " << v.kind;
    if (v.piece >= 0) out << " piece " << v.piece << " at s=" << v.s;
    if (v.region >= 0) out << " region " << v.region;
    if (v.face >= 0) out << " face " << v.face;
    if (!v.obstacle.empty()) out << " obstacle '" << v.obstacle << "'";
    if (v.amount > 0) out << " by " << v.amount << " m";
  }
  report.summary = out.str();
  return report;
}

}  // namespace clutterfly::planning
