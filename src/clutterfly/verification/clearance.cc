#include "clutterfly/verification/clearance.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "clutterfly/environment/environment.h"
#include "clutterfly/trajectory/bernstein.h"
#include "clutterfly/trajectory/polynomial_roots.h"
#include "clutterfly/geometry/vpolytope.h"
#include "clutterfly/verification/hull_distance.h"

namespace clutterfly::verification {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A sub-piece p_j restricted to [s0, s1] of normalized time, by its own Bernstein control points
// (one per column), and the obstacles that may still come nearer than the current threshold.
struct Node {
  int piece{0};
  double s0{0.0};
  double s1{1.0};
  Eigen::Matrix3Xd q;
  std::vector<int> candidates;
  double lower{kInf};
};

struct NodeGreater {
  bool operator()(const Node& x, const Node& y) const { return x.lower > y.lower; }
};

// de Casteljau at s = 1/2: control points (columns here) of the two halves.
void SplitInHalf(const Eigen::Matrix3Xd& q, Eigen::Matrix3Xd& left, Eigen::Matrix3Xd& right) {
  const trajectory::BernsteinSplit halves = trajectory::SplitBernstein(q.transpose(), 0.5);
  left = halves.left.transpose();
  right = halves.right.transpose();
}

double BoxDistance(const Eigen::AlignedBox3d& x, const Eigen::AlignedBox3d& y) {
  const Eigen::Vector3d gap =
      (x.min() - y.max()).cwiseMax(y.min() - x.max()).cwiseMax(Eigen::Vector3d::Zero());
  return gap.norm();
}

Eigen::AlignedBox3d BoxOf(const Eigen::Matrix3Xd& p) {
  return Eigen::AlignedBox3d(p.rowwise().minCoeff(), p.rowwise().maxCoeff());
}

void CheckTrajectory(const trajectory::PiecewisePolynomial& trajectory, const char* caller) {
  if (trajectory.empty()) {
    throw std::invalid_argument(std::string(caller) +
                                ": trajectory has no piece; expected at least one");
  }
  if (trajectory.dim() < 3) {
    throw std::invalid_argument(std::string(caller) + ": trajectory has " +
                                std::to_string(trajectory.dim()) +
                                " outputs; expected at least 3 (x, y, z)");
  }
}

class ClearanceChecker {
 public:
  ClearanceChecker(const trajectory::PiecewisePolynomial& trajectory,
                   const std::vector<Eigen::Matrix3Xd>& obstacles, double radius,
                   const ClearanceOptions& options)
      : trajectory_(trajectory), obstacles_(obstacles), radius_(radius), options_(options) {
    boxes_.reserve(obstacles.size());
    for (const auto& o : obstacles) boxes_.push_back(BoxOf(o));
    gjk_.absolute_tolerance = 0.1 * options.distance_tolerance;
    gjk_.relative_tolerance = 0.0;
  }

  ClearanceResult Run() {
    result_.radius = radius_;
    if (obstacles_.empty()) {
      result_.verdict = ClearanceVerdict::kClear;
      return result_;
    }
    std::vector<int> all(obstacles_.size());
    for (int k = 0; k < static_cast<int>(all.size()); ++k) all[k] = k;

    for (int j = 0; j < trajectory_.num_pieces(); ++j) {
      Node root;
      root.piece = j;
      root.q = trajectory_.control_points(j).leftCols(3).transpose();
      const int d = static_cast<int>(root.q.cols()) - 1;
      ProbeCurvePoint(j, 0.0, root.q.col(0), all);
      ProbeCurvePoint(j, 1.0, root.q.col(d), all);
      Examine(std::move(root), all);
      if (Decided()) break;
    }

    while (!heap_.empty() && !Decided()) {
      std::pop_heap(heap_.begin(), heap_.end(), NodeGreater());
      Node node = std::move(heap_.back());
      heap_.pop_back();
      if (options_.stop_when_decided && node.lower >= radius_) {
        Discard(node.lower);
        break;  // every remaining node is at least as far: clear
      }
      if (node.lower >= Threshold()) {
        Discard(node.lower);
        break;  // every remaining node is at least as far: m is known to the tolerance
      }
      if (result_.nodes >= options_.max_nodes) {
        result_.limit_reached = true;
        Discard(node.lower);
        break;
      }
      if (0.5 * (node.s1 - node.s0) < options_.min_interval) {
        result_.limit_reached = true;
        Discard(node.lower);
        continue;
      }
      Node left, right;
      left.piece = right.piece = node.piece;
      const double mid = 0.5 * (node.s0 + node.s1);
      left.s0 = node.s0;
      left.s1 = mid;
      right.s0 = mid;
      right.s1 = node.s1;
      SplitInHalf(node.q, left.q, right.q);
      ProbeCurvePoint(node.piece, mid, left.q.col(left.q.cols() - 1), node.candidates);
      Examine(std::move(left), node.candidates);
      Examine(std::move(right), node.candidates);
    }
    for (const Node& n : heap_) Discard(n.lower);
    heap_.clear();

    result_.min_distance_lower = std::max(0.0, std::min(discarded_lower_, result_.min_distance_upper));
    if (result_.min_distance_lower >= radius_) {
      result_.verdict = ClearanceVerdict::kClear;
    } else if (result_.min_distance_upper < radius_) {
      result_.verdict = ClearanceVerdict::kPenetrates;
    } else {
      result_.verdict = ClearanceVerdict::kUndecided;
    }
    return result_;
  }

 private:
  // Nodes and obstacles whose lower bound reaches this cannot change the answer.
  double Threshold() const {
    double t = result_.min_distance_upper - options_.distance_tolerance;
    if (options_.stop_when_decided) t = std::min(t, radius_);
    return t;
  }

  bool Decided() const {
    return options_.stop_when_decided && result_.min_distance_upper < radius_;
  }

  void Discard(double lower) { discarded_lower_ = std::min(discarded_lower_, lower); }

  // A point on the curve: its distance to any obstacle bounds m from above.
  void ProbeCurvePoint(int piece, double s, const Eigen::Vector3d& p,
                       const std::vector<int>& candidates) {
    const Eigen::AlignedBox3d point_box(p, p);
    for (int k : candidates) {
      if (BoxDistance(point_box, boxes_[k]) >= result_.min_distance_upper) continue;
      HullDistanceOptions opts = gjk_;
      opts.stop_above = result_.min_distance_upper;
      const HullDistance hd = internal::DistanceBetweenHullsUnchecked(p, obstacles_[k], opts);
      if (hd.upper < result_.min_distance_upper) {
        result_.min_distance_upper = hd.upper;
        result_.worst_piece = piece;
        result_.worst_time =
            trajectory_.start_time(piece) + std::clamp(s, 0.0, 1.0) * trajectory_.duration(piece);
        result_.worst_obstacle = k;
        result_.worst_point = p;
        result_.worst_obstacle_point = hd.point_b;
      }
    }
  }

  // Bounds the node against the parent's candidate obstacles, keeps those that may still come
  // nearer than the threshold, and queues the node if any remain.
  void Examine(Node node, const std::vector<int>& parent_candidates) {
    ++result_.nodes;
    const Eigen::AlignedBox3d box = BoxOf(node.q);
    node.candidates.clear();
    node.lower = kInf;
    for (int k : parent_candidates) {
      const double threshold = Threshold();
      const double box_lower = BoxDistance(box, boxes_[k]);
      if (box_lower >= threshold) {
        Discard(box_lower);
        continue;
      }
      HullDistanceOptions opts = gjk_;
      opts.stop_above = threshold;
      const HullDistance hd = internal::DistanceBetweenHullsUnchecked(node.q, obstacles_[k], opts);
      if (hd.lower >= threshold) {
        Discard(hd.lower);
        continue;
      }
      node.candidates.push_back(k);
      node.lower = std::min(node.lower, hd.lower);
    }
    if (node.candidates.empty()) return;
    heap_.push_back(std::move(node));
    std::push_heap(heap_.begin(), heap_.end(), NodeGreater());
  }

  const trajectory::PiecewisePolynomial& trajectory_;
  const std::vector<Eigen::Matrix3Xd>& obstacles_;
  const double radius_;
  const ClearanceOptions options_;
  std::vector<Eigen::AlignedBox3d> boxes_;
  HullDistanceOptions gjk_;
  std::vector<Node> heap_;
  double discarded_lower_{kInf};
  ClearanceResult result_;
};

void CheckClearanceArguments(const trajectory::PiecewisePolynomial& trajectory,
                             const std::vector<Eigen::Matrix3Xd>& obstacles, double radius,
                             const ClearanceOptions& options) {
  CheckTrajectory(trajectory, "CheckClearance");
  if (!(radius >= 0.0) || !std::isfinite(radius)) {
    throw std::invalid_argument("CheckClearance: radius = " + std::to_string(radius) +
                                "; expected a finite value >= 0 (metres)");
  }
  for (size_t k = 0; k < obstacles.size(); ++k) {
    if (obstacles[k].cols() == 0) {
      throw std::invalid_argument("CheckClearance: obstacle " + std::to_string(k) +
                                  " has no point; expected at least one vertex");
    }
    if (!obstacles[k].allFinite()) {
      throw std::invalid_argument("CheckClearance: obstacle " + std::to_string(k) +
                                  " has a non-finite coordinate; expected finite metres");
    }
  }
  if (!(options.distance_tolerance > 0.0) || !std::isfinite(options.distance_tolerance)) {
    throw std::invalid_argument("ClearanceOptions::distance_tolerance = " +
                                std::to_string(options.distance_tolerance) +
                                "; expected a finite value > 0 (metres)");
  }
  if (!(options.min_interval > 0.0 && options.min_interval < 1.0)) {
    throw std::invalid_argument("ClearanceOptions::min_interval = " +
                                std::to_string(options.min_interval) + "; expected in (0, 1)");
  }
  if (options.max_nodes <= 0) {
    throw std::invalid_argument("ClearanceOptions::max_nodes = " +
                                std::to_string(options.max_nodes) + "; expected > 0");
  }
  if (!trajectory.all_control_points().empty()) {
    for (int j = 0; j < trajectory.num_pieces(); ++j) {
      if (!trajectory.control_points(j).allFinite()) {
        throw std::invalid_argument("CheckClearance: piece " + std::to_string(j) +
                                    " has a non-finite control point");
      }
    }
  }
}

}  // namespace

std::string_view ToString(ClearanceVerdict verdict) {
  switch (verdict) {
    case ClearanceVerdict::kClear:
      return "clear";
    case ClearanceVerdict::kPenetrates:
      return "penetrates";
    case ClearanceVerdict::kUndecided:
      return "undecided";
  }
  return "unknown";
}

ClearanceResult CheckClearance(const trajectory::PiecewisePolynomial& trajectory,
                               const std::vector<Eigen::Matrix3Xd>& obstacles, double radius,
                               const ClearanceOptions& options) {
  CheckClearanceArguments(trajectory, obstacles, radius, options);
  ClearanceChecker checker(trajectory, obstacles, radius, options);
  return checker.Run();
}

ClearanceResult CheckClearance(const trajectory::PiecewisePolynomial& trajectory,
                               const std::vector<environment::Obstacle>& obstacles, double radius,
                               const ClearanceOptions& options) {
  std::vector<Eigen::Matrix3Xd> points;
  points.reserve(obstacles.size());
  for (const auto& o : obstacles) points.push_back(o.hull.vertices());
  return CheckClearance(trajectory, points, radius, options);
}

ClearanceResult CheckClearance(const trajectory::PiecewisePolynomial& trajectory,
                               const std::vector<geometry::VPolytope>& obstacles, double radius,
                               const ClearanceOptions& options) {
  std::vector<Eigen::Matrix3Xd> points;
  points.reserve(obstacles.size());
  for (const auto& o : obstacles) points.push_back(o.vertices());
  return CheckClearance(trajectory, points, radius, options);
}

BoundsCheckResult CheckWithinBounds(const trajectory::PiecewisePolynomial& trajectory,
                                    const Eigen::AlignedBox3d& bounds, double tolerance) {
  CheckTrajectory(trajectory, "CheckWithinBounds");
  if (!bounds.min().allFinite() || !bounds.max().allFinite() || bounds.isEmpty()) {
    throw std::invalid_argument(
        "CheckWithinBounds: bounds are empty or not finite; expected min <= max, finite metres");
  }
  if (!(tolerance >= 0.0)) {
    throw std::invalid_argument("CheckWithinBounds: tolerance = " + std::to_string(tolerance) +
                                "; expected >= 0 (metres)");
  }
  BoundsCheckResult result;
  const int d = trajectory.degree();
  const Eigen::MatrixXd to_monomial = trajectory::BernsteinToMonomial(d);
  for (int j = 0; j < trajectory.num_pieces(); ++j) {
    const Eigen::MatrixXd& P = trajectory.control_points(j);
    for (int axis = 0; axis < 3; ++axis) {
      std::vector<double> candidates = {0.0, 1.0};
      if (d >= 2) {
        const Eigen::VectorXd c = to_monomial * P.col(axis);
        Eigen::VectorXd dc(d);
        for (int k = 1; k <= d; ++k) dc[k - 1] = k * c[k];
        const std::vector<double> roots = trajectory::RealRootsInInterval(dc, 0.0, 1.0);
        candidates.insert(candidates.end(), roots.begin(), roots.end());
      }
      for (double s : candidates) {
        const double x = trajectory.EvaluatePiece(j, s)[axis];
        const double violation = std::max(x - bounds.max()[axis], bounds.min()[axis] - x);
        if (violation > result.max_violation) {
          result.max_violation = violation;
          result.worst_axis = axis;
          result.worst_time = trajectory.start_time(j) + s * trajectory.duration(j);
        }
      }
    }
  }
  result.inside = result.max_violation <= tolerance;
  return result;
}

}  // namespace clutterfly::verification
