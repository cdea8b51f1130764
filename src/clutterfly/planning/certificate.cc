#include "clutterfly/planning/certificate.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "clutterfly/trajectory/bernstein.h"

namespace clutterfly::planning {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

/** True if some face a.x <= b of `region` has every point of `vertices` strictly beyond it,
a.v >= b + 1e-9 (1 + |b|): then the hull of the points, the obstacle, lies outside the region. */
bool SeparatedByAFace(const geometry::HPolytope& region, const Eigen::Matrix3Xd& vertices) {
  if (vertices.cols() == 0) return false;
  for (int f = 0; f < region.num_faces(); ++f) {
    const double b = region.b()[f];
    const double lowest = (region.A().row(f) * vertices).minCoeff();
    if (lowest >= b + 1e-9 * (1.0 + std::abs(b))) return true;
  }
  return false;
}
constexpr double kUnit = std::numeric_limits<double>::epsilon() / 2;
/** Allowance (metres) on the exact minimum from root finding, and on the bounds check. */
constexpr double kRoundOff = 1e-9;

/** Rigorous lower bound of the polynomial with Bernstein coefficients c on its interval:
min(c) - err if that reaches `target`, else the smaller of the bounds of the two halves (de
Casteljau at 1/2). `err` is the absolute error already in c; every level adds at most
(degree + 1) * 2u * max|c| (each average (x + y) / 2 is exact up to one rounding). Returns early
with a value below target once one is proven (an end coefficient is a value of the polynomial),
or min(c) - err at depth 0. */
double LowerBound(const Eigen::VectorXd& c, double err, double target, int depth) {
  const int d = static_cast<int>(c.size()) - 1;
  const double lo = c.minCoeff() - err;
  if (lo >= target || depth == 0) return lo;
  const double end = std::min(c[0], c[d]) + err;
  if (end < target) return std::min(c[0], c[d]) - err;
  // At s = 1/2 every entry of de Casteljau's triangle is 0.5 x + 0.5 y: one rounding each.
  const trajectory::BernsteinSplit halves = trajectory::SplitBernstein(c, 0.5);
  const double next_err = err + (d + 1) * 2 * kUnit * c.cwiseAbs().maxCoeff();
  const double a = LowerBound(halves.left.col(0), next_err, target, depth - 1);
  if (a < target) return a;
  return std::min(a, LowerBound(halves.right.col(0), next_err, target, depth - 1));
}

}  // namespace

const char* ToString(CertificateViolation::Kind kind) {
  switch (kind) {
    case CertificateViolation::Kind::kPieceFace: return "piece-face";
    case CertificateViolation::Kind::kRegionObstacle: return "region-obstacle";
    case CertificateViolation::Kind::kRegionBounds: return "region-bounds";
  }
  return "unknown";
}

CertificateReport CertifyTrajectory(const trajectory::PiecewisePolynomial& trajectory,
                                    const std::vector<int>& piece_regions,
                                    const std::vector<geometry::HPolytope>& regions,
                                    const std::vector<environment::Obstacle>& inflated_obstacles,
                                    const Eigen::AlignedBox3d& bounds,
                                    const CertificateOptions& options) {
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
  if (trajectory.num_pieces() > 0 && trajectory.dim() < 3) {
    throw std::invalid_argument("CertifyTrajectory: expected at least 3 outputs (x, y, z), got " +
                                std::to_string(trajectory.dim()));
  }
  if (!(options.margin >= 0.0) || !std::isfinite(options.margin)) {
    throw std::invalid_argument("CertifyTrajectory: options.margin must be a finite distance >= 0, got " +
                                std::to_string(options.margin));
  }
  if (!(options.overlap_tolerance >= 0.0) || options.max_depth < 0) {
    throw std::invalid_argument(
        "CertifyTrajectory: options.overlap_tolerance and options.max_depth must be >= 0");
  }
  CertificateReport report;
  report.margin = options.margin;
  report.min_face_slack = std::numeric_limits<double>::infinity();
  report.proven_min_face_slack = std::numeric_limits<double>::infinity();
  // 1. Every piece inside its region, `margin` inside every face, for all s in [0, 1].
  for (int j = 0; j < trajectory.num_pieces(); ++j) {
    const geometry::HPolytope& region = regions[piece_regions[j]];
    const Eigen::MatrixXd P = trajectory.control_points(j).leftCols(3);
    ++report.pieces_checked;
    for (int f = 0; f < region.num_faces(); ++f) {
      ++report.faces_checked;
      const Eigen::Vector3d a = region.A().row(f).transpose();
      const double b = region.b()[f];
      // Bernstein coefficients of b - a.p(s) are b - a.P_i (affine invariance).
      const Eigen::VectorXd q = (b - (P * a).array()).matrix();
      double scale = 0.0;
      for (int i = 0; i < P.rows(); ++i) {
        scale = std::max(scale, std::abs(b) + a.cwiseAbs().dot(P.row(i).transpose().cwiseAbs()));
      }
      const double err = 5 * kUnit * scale;  // 3 products, 3 sums, one subtraction
      const double proven = LowerBound(q, err, options.margin, options.max_depth);
      const trajectory::IntervalMinimum exact = trajectory::ExactMinimumOnUnitInterval(q);
      report.min_face_slack = std::min(report.min_face_slack, exact.value);
      report.proven_min_face_slack = std::min(report.proven_min_face_slack, proven);
      if (proven < options.margin || exact.value < options.margin - kRoundOff) {
        CertificateViolation v;
        v.kind = CertificateViolation::Kind::kPieceFace;
        v.piece = j;
        v.region = piece_regions[j];
        v.face = f;
        v.s = exact.argmin;
        v.amount = options.margin - std::min(exact.value, proven);
        report.violations.push_back(v);
      }
    }
  }
  // 2. and 3. Every used region disjoint from the inflated obstacles and inside the bounds.
  const std::set<int> used(piece_regions.begin(), piece_regions.end());
  // Each obstacle's bounding box once (an empty hull gets the whole space: always tested).
  std::vector<Eigen::AlignedBox3d> obstacle_boxes;
  obstacle_boxes.reserve(inflated_obstacles.size());
  for (const environment::Obstacle& o : inflated_obstacles) {
    const Eigen::Matrix3Xd& V = o.hull.vertices();
    obstacle_boxes.push_back(
        V.cols() > 0 ? Eigen::AlignedBox3d(V.rowwise().minCoeff(), V.rowwise().maxCoeff())
                     : Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-kInfinity),
                                           Eigen::Vector3d::Constant(kInfinity)));
  }
  for (int r : used) {
    const geometry::HPolytope& region = regions[r];
    const Eigen::AlignedBox3d region_box = region.BoundingBox();
    for (std::size_t k = 0; k < inflated_obstacles.size(); ++k) {
      const environment::Obstacle& o = inflated_obstacles[k];
      ++report.region_obstacle_pairs_checked;
      // Separated by an axis plane: disjoint.
      if (!obstacle_boxes[k].intersects(region_box)) continue;
      // A face of the region with every vertex of the obstacle's hull beyond it separates them
      // (IRIS puts such a face between a region and each obstacle); else the LP decides.
      if (SeparatedByAFace(region, o.hull.vertices())) continue;
      if (region.Intersects(o.halfspaces, options.overlap_tolerance)) {
        CertificateViolation v;
        v.kind = CertificateViolation::Kind::kRegionObstacle;
        v.region = r;
        v.obstacle = o.name;
        report.violations.push_back(v);
      }
    }
    const Eigen::Vector3d lo = region_box.min() - bounds.min();
    const Eigen::Vector3d hi = bounds.max() - region_box.max();
    const double outside = -std::min(lo.minCoeff(), hi.minCoeff());
    if (outside > kRoundOff) {
      CertificateViolation v;
      v.kind = CertificateViolation::Kind::kRegionBounds;
      v.region = r;
      v.amount = outside;
      report.violations.push_back(v);
    }
  }
  report.certified = report.violations.empty();
  std::ostringstream out;
  if (report.certified) {
    out << "certified: " << report.pieces_checked << " pieces, " << report.faces_checked
        << " piece-face pairs (min slack " << report.min_face_slack << " m";
    if (options.margin > 0.0) out << ", required " << options.margin << " m";
    out << "), " << report.region_obstacle_pairs_checked << " region-obstacle pairs";
  } else {
    const CertificateViolation& v = report.violations.front();
    out << "NOT certified (" << report.violations.size() << " violations); first: "
        << ToString(v.kind);
    if (v.piece >= 0) out << " piece " << v.piece << " at s=" << v.s;
    if (v.region >= 0) out << " region " << v.region;
    if (v.face >= 0) out << " face " << v.face;
    if (!v.obstacle.empty()) out << " obstacle '" << v.obstacle << "'";
    if (v.amount > 0) out << " by " << v.amount << " m";
    if (v.kind == CertificateViolation::Kind::kPieceFace && options.margin > 0.0) {
      out << " (required margin " << options.margin << " m, min slack " << report.min_face_slack
          << " m)";
    }
  }
  report.summary = out.str();
  return report;
}

}  // namespace clutterfly::planning
