#pragma once
/** @file
Exact nearest points of convex hulls of finite point sets in R^3 (Wolfe's minimum-norm-point
algorithm: P. Wolfe, "Finding the nearest point in a polytope", Math. Programming 11, 1976).

The algorithm keeps a "corral" of at most 4 affinely independent points whose affine minimum-norm
point lies in their relative interior, and adds the point that most decreases the norm until no
point does. Everything runs on fixed-size 3-D types: no heap allocation after the call starts.
Duplicate, collinear and coplanar points are fine (they never enter a corral twice). */

#include <array>

#include <Eigen/Core>

namespace clutterfly::geometry {

/** Stopping tolerance of Wolfe's algorithm, relative to the largest squared norm among the
points involved: the result is optimal up to round-off of that order. */
inline constexpr double kWolfeTolerance = 1e-12;

/** Nearest point of conv(points) to a query (the origin for MinimumNormPoint()). */
struct MinimumNormPointResult {
  /** The nearest point (metres). */
  Eigen::Vector3d point{0, 0, 0};
  /** Its distance from the query (metres; 0 up to round-off when the query is inside). */
  double distance{0.0};
  /** Number of points in the final corral (1 to 4). */
  int support_size{0};
  /** Column indices of the corral points; the first support_size entries are used. */
  std::array<int, 4> support{-1, -1, -1, -1};
  /** Barycentric weights of `point` on the support (positive, sum 1). */
  std::array<double, 4> weights{0, 0, 0, 0};
  /** Major iterations (points added). */
  int iterations{0};
};

/** The point of conv(points) nearest the origin, with its support.
@throws std::invalid_argument if there is no point or an entry is not finite. */
[[nodiscard]] MinimumNormPointResult MinimumNormPoint(
    const Eigen::Ref<const Eigen::Matrix3Xd>& points);

/** The point of conv(points) nearest `query` (same as MinimumNormPoint() of points - query,
without forming the difference). `point` is returned in the frame of `points`.
@throws std::invalid_argument as MinimumNormPoint(), or if query is not finite. */
[[nodiscard]] MinimumNormPointResult ClosestPointInHull(
    const Eigen::Ref<const Eigen::Matrix3Xd>& points, const Eigen::Vector3d& query);

/** The point nearest the origin of conv{M (p_j - c)} for a linear map M (e.g. M = C^{-1}, c = d
in the normalized frame of an ellipsoid {C u + d : |u| <= 1}, as IRIS needs). The support step
uses p_j . (M^T x), so the transformed points are never formed; `point` and `distance` are in the
transformed frame, `support` indexes the columns of `points`.
@throws std::invalid_argument as MinimumNormPoint(), or if M or c is not finite. */
[[nodiscard]] MinimumNormPointResult MinimumNormPointInFrame(
    const Eigen::Ref<const Eigen::Matrix3Xd>& points, const Eigen::Matrix3d& M,
    const Eigen::Vector3d& c);

/** Nearest points of two hulls conv(P) and conv(Q). */
struct HullDistanceResult {
  /** Euclidean distance (metres) between the hulls; 0 up to round-off if they intersect. */
  double distance{0.0};
  /** Witness points: point_p in conv(P), point_q in conv(Q), |point_p - point_q| = distance. */
  Eigen::Vector3d point_p{0, 0, 0};
  Eigen::Vector3d point_q{0, 0, 0};
  /** Major iterations of Wolfe's algorithm. */
  int iterations{0};
};

/** Distance between conv(P) and conv(Q): Wolfe's algorithm on the Minkowski difference P - Q,
whose support point in a direction splits into one support point of each set (so the
|P| |Q| difference points are never formed). Use it for segment-to-polytope distances (P = the
two end points). @throws std::invalid_argument if either set is empty or not finite. */
[[nodiscard]] HullDistanceResult HullDistance(const Eigen::Ref<const Eigen::Matrix3Xd>& P,
                                              const Eigen::Ref<const Eigen::Matrix3Xd>& Q);

}  // namespace clutterfly::geometry
