#pragma once
/** @file
Convex polytopes in half-space form, {x in R^3 : A x <= b}. */

#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace clutterfly::geometry {

class VPolytope;

/** A convex polyhedron {x : A x <= b} in R^3 (metres, world frame unless said otherwise).

Rows of A are normalized to unit length on construction (b scaled with them), so b(i) is the
signed distance of face i from the origin and A.row(i) its outward unit normal. The set may be
empty or unbounded; functions that need a bounded, non-empty set say so. */
class HPolytope {
 public:
  /** The whole space (no faces). */
  HPolytope() = default;

  /** Builds {x : A x <= b}, normalizing each row.
  @throws std::invalid_argument if A.rows() != b.size(), if any entry is not finite, or if a row
  of A has norm below 1e-12 ("row i of A is zero"). */
  HPolytope(Eigen::MatrixX3d A, Eigen::VectorXd b);

  /** The axis-aligned box as 6 faces (+x, -x, +y, -y, +z, -z in that order).
  @throws std::invalid_argument if the box is empty or not finite. */
  static HPolytope FromBox(const Eigen::AlignedBox3d& box);

  /** Outward unit face normals, one per row. */
  const Eigen::MatrixX3d& A() const { return A_; }
  /** Offsets: face i is {x : A.row(i) x = b(i)}. Metres. */
  const Eigen::VectorXd& b() const { return b_; }
  int num_faces() const { return static_cast<int>(b_.size()); }

  /** True if A x <= b + tol holds row by row (tol in metres, since rows are unit). */
  bool Contains(const Eigen::Vector3d& x, double tol = 0.0) const;

  /** Largest A.row(i) x - b(i): negative inside (minus the distance to the nearest face plane),
  positive outside. Metres. Returns -infinity with no faces. */
  double MaxViolation(const Eigen::Vector3d& x) const;

  /** Faces of both (no redundancy removal). */
  HPolytope Intersection(const HPolytope& other) const;

  /** Every face moved outward along its normal by `distance` (metres): b + distance.
  This is the paper's obstacle inflation; it contains the Minkowski sum with a ball of that
  radius (see environment/inflation.h for the argument).
  @throws std::invalid_argument if distance is negative or not finite. */
  HPolytope Inflated(double distance) const;

  /** Removes faces implied by the others (an LP per face). `tol` in metres: a face whose
  removal lets the set grow by no more than tol past it is redundant. Empty sets are returned
  unchanged. */
  HPolytope ReduceRedundant(double tol = 1e-9) const;

  /** True if the set has no point (LP). */
  bool IsEmpty() const;

  /** True if the set is bounded and non-empty (LP). */
  bool IsBounded() const;

  /** Centre and radius (metres) of the largest ball inside (LP). Radius is negative if the set
  is empty and +infinity if unbounded in a way that admits arbitrarily large balls. */
  struct Ball {
    Eigen::Vector3d center;
    double radius;
  };
  Ball ChebyshevBall() const;

  /** Intersection test with another H-polytope (one LP). `tol`: the two may overlap by less
  than this (metres) and still count as disjoint; pass a negative tol to count touching as
  intersecting with margin. The overlap is measured as the radius of the largest ball inside the
  intersection (min over x of the largest face violation of either set, negated): true iff that
  radius exceeds tol. Two boxes overlapping by a 2 cm slab overlap by 1 cm in this sense. */
  bool Intersects(const HPolytope& other, double tol = 0.0) const;

  /** Euclidean distance (metres) from x to the set; 0 inside. Exact (small QP).
  @throws std::logic_error if the set is empty. */
  double Distance(const Eigen::Vector3d& x) const;

  /** Axis-aligned bounding box (6 LPs). @throws std::logic_error if empty or unbounded. */
  Eigen::AlignedBox3d BoundingBox() const;

  /** Vertices by qhull (dual hull). @throws std::logic_error if empty, unbounded or
  lower-dimensional. */
  VPolytope ToVPolytope() const;

  /** Volume in m^3 (through the vertex form). @throws as ToVPolytope(). */
  double Volume() const;

 private:
  Eigen::MatrixX3d A_;
  Eigen::VectorXd b_;
};

}  // namespace clutterfly::geometry
