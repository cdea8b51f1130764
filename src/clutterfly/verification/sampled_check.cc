#include "clutterfly/verification/sampled_check.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>

namespace clutterfly::verification {
namespace internal {
namespace {

double Cross2(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Andrew's monotone chain: indices of the strictly convex hull, counter-clockwise.
std::vector<int> ConvexHull2d(const std::vector<Eigen::Vector2d>& p, const std::vector<int>& ids,
                              double tol) {
  std::vector<int> order(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return p[a].x() < p[b].x() || (p[a].x() == p[b].x() && p[a].y() < p[b].y());
  });
  std::vector<int> hull(2 * order.size());
  int k = 0;
  for (int i : order) {
    while (k >= 2 && Cross2(p[hull[k - 2]], p[hull[k - 1]], p[i]) <= tol) --k;
    hull[k++] = i;
  }
  const int lower_size = k + 1;
  for (int t = static_cast<int>(order.size()) - 2; t >= 0; --t) {
    const int i = order[t];
    while (k >= lower_size && Cross2(p[hull[k - 2]], p[hull[k - 1]], p[i]) <= tol) --k;
    hull[k++] = i;
  }
  hull.resize(std::max(0, k - 1));
  std::vector<int> out;
  out.reserve(hull.size());
  for (int i : hull) out.push_back(ids[i]);
  return out;
}

}  // namespace

HullFaces ComputeHullFaces(const Eigen::Matrix3Xd& points) {
  if (points.cols() < 4) {
    throw std::invalid_argument("ComputeHullFaces: " + std::to_string(points.cols()) +
                                " points; expected at least 4 affinely independent points");
  }
  if (!points.allFinite()) {
    throw std::invalid_argument("ComputeHullFaces: a coordinate is not finite");
  }
  const Eigen::Vector3d lo = points.rowwise().minCoeff();
  const Eigen::Vector3d hi = points.rowwise().maxCoeff();
  const double scale = std::max((hi - lo).maxCoeff(), 1e-300);
  const double tol = 1e-9 * scale;
  const Eigen::Vector3d centroid = points.rowwise().mean();
  const Eigen::Matrix3Xd centered = points.colwise() - centroid;
  const Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(centered);
  if (svd.singularValues()[2] <= 1e-9 * std::max(svd.singularValues()[0], 1e-300)) {
    throw std::invalid_argument(
        "ComputeHullFaces: the points are coplanar or collinear; expected a solid hull");
  }
  const int n = static_cast<int>(points.cols());
  struct Plane {
    Eigen::Vector3d normal;
    double offset;
  };
  std::vector<Plane> planes;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      for (int k = j + 1; k < n; ++k) {
        Eigen::Vector3d normal =
            (points.col(j) - points.col(i)).cross(points.col(k) - points.col(i));
        const double len = normal.norm();
        if (!(len > 1e-12 * scale * scale)) continue;
        normal /= len;
        double offset = normal.dot(points.col(i));
        const Eigen::RowVectorXd side = normal.transpose() * points - Eigen::RowVectorXd::Constant(n, offset);
        if (side.maxCoeff() <= tol) {
          // outward already
        } else if (side.minCoeff() >= -tol) {
          normal = -normal;
          offset = -offset;
        } else {
          continue;
        }
        bool seen = false;
        for (const Plane& q : planes) {
          if (q.normal.dot(normal) > 1.0 - 1e-9 && std::abs(q.offset - offset) <= tol) {
            seen = true;
            break;
          }
        }
        if (!seen) planes.push_back({normal, offset});
      }
    }
  }
  std::vector<int> remap(n, -1);
  std::vector<int> kept;
  std::vector<std::vector<int>> faces;
  for (const Plane& plane : planes) {
    std::vector<int> on;
    for (int i = 0; i < n; ++i) {
      if (std::abs(plane.normal.dot(points.col(i)) - plane.offset) <= tol) on.push_back(i);
    }
    // Drop exact duplicates so the 2-D hull sees distinct points.
    std::vector<int> distinct;
    for (int i : on) {
      bool dup = false;
      for (int j : distinct) dup |= (points.col(i) - points.col(j)).norm() <= tol;
      if (!dup) distinct.push_back(i);
    }
    if (distinct.size() < 3) continue;
    const Eigen::Vector3d u = plane.normal.unitOrthogonal();
    const Eigen::Vector3d v = plane.normal.cross(u);
    std::vector<Eigen::Vector2d> p2(distinct.size());
    for (size_t t = 0; t < distinct.size(); ++t) {
      p2[t] = Eigen::Vector2d(u.dot(points.col(distinct[t])), v.dot(points.col(distinct[t])));
    }
    std::vector<int> polygon = ConvexHull2d(p2, distinct, tol * scale);
    if (polygon.size() < 3) continue;
    for (int& i : polygon) {
      if (remap[i] < 0) {
        remap[i] = static_cast<int>(kept.size());
        kept.push_back(i);
      }
      i = remap[i];
    }
    faces.push_back(std::move(polygon));
  }
  HullFaces out;
  out.vertices.resize(3, static_cast<int>(kept.size()));
  for (size_t t = 0; t < kept.size(); ++t) out.vertices.col(static_cast<int>(t)) = points.col(kept[t]);
  out.faces = std::move(faces);
  return out;
}

}  // namespace internal

namespace {

void CheckCommon(const trajectory::PiecewisePolynomial& trajectory,
                 const SampledCheckOptions& options, const char* caller) {
  if (trajectory.empty()) {
    throw std::invalid_argument(std::string(caller) +
                                ": trajectory has no piece; expected at least one");
  }
  if (trajectory.dim() < 3) {
    throw std::invalid_argument(std::string(caller) + ": trajectory has " +
                                std::to_string(trajectory.dim()) +
                                " outputs; expected at least 3 (x, y, z)");
  }
  if (options.samples_per_piece < 2) {
    throw std::invalid_argument("SampledCheckOptions::samples_per_piece = " +
                                std::to_string(options.samples_per_piece) + "; expected >= 2");
  }
}

double PointBoxDistance(const Eigen::Vector3d& p, const Eigen::AlignedBox3d& box) {
  return (box.min() - p).cwiseMax(p - box.max()).cwiseMax(Eigen::Vector3d::Zero()).norm();
}

}  // namespace

SampledClearanceResult SampleClearanceFcl(const trajectory::PiecewisePolynomial& trajectory,
                                          const std::vector<Eigen::Matrix3Xd>& obstacles,
                                          double radius, const SampledCheckOptions& options) {
  CheckCommon(trajectory, options, "SampleClearanceFcl");
  if (!(radius > 0.0) || !std::isfinite(radius)) {
    throw std::invalid_argument("SampleClearanceFcl: radius = " + std::to_string(radius) +
                                "; expected a finite value > 0 (metres)");
  }
  std::vector<fcl::CollisionObjectd> objects;
  std::vector<Eigen::AlignedBox3d> boxes;
  objects.reserve(obstacles.size());
  for (size_t k = 0; k < obstacles.size(); ++k) {
    internal::HullFaces hull;
    try {
      hull = internal::ComputeHullFaces(obstacles[k]);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("SampleClearanceFcl: obstacle " + std::to_string(k) + ": " +
                                  e.what());
    }
    auto vertices = std::make_shared<std::vector<fcl::Vector3d>>();
    for (int i = 0; i < hull.vertices.cols(); ++i) vertices->push_back(hull.vertices.col(i));
    auto faces = std::make_shared<std::vector<int>>();
    for (const auto& f : hull.faces) {
      faces->push_back(static_cast<int>(f.size()));
      faces->insert(faces->end(), f.begin(), f.end());
    }
    auto convex = std::make_shared<fcl::Convexd>(vertices, static_cast<int>(hull.faces.size()), faces);
    objects.emplace_back(convex, fcl::Transform3d::Identity());
    objects.back().computeAABB();
    boxes.emplace_back(hull.vertices.rowwise().minCoeff(), hull.vertices.rowwise().maxCoeff());
  }
  auto sphere = std::make_shared<fcl::Sphered>(radius);
  fcl::CollisionObjectd ball(sphere, fcl::Transform3d::Identity());

  fcl::CollisionRequestd collision_request;
  collision_request.gjk_solver_type = fcl::GST_LIBCCD;
  fcl::DistanceRequestd distance_request;
  distance_request.gjk_solver_type = fcl::GST_LIBCCD;
  distance_request.distance_tolerance = 1e-10;

  SampledClearanceResult result;
  const int m = options.samples_per_piece;
  for (int j = 0; j < trajectory.num_pieces(); ++j) {
    for (int i = 0; i < m; ++i) {
      const double s = static_cast<double>(i) / (m - 1);
      const double t = trajectory.start_time(j) + s * trajectory.duration(j);
      const Eigen::Vector3d p = trajectory.EvaluatePiece(j, s).head<3>();
      ++result.samples;
      fcl::Transform3d tf = fcl::Transform3d::Identity();
      tf.translation() = p;
      ball.setTransform(tf);
      ball.computeAABB();
      bool colliding = false;
      for (size_t k = 0; k < objects.size(); ++k) {
        const double box_distance = PointBoxDistance(p, boxes[k]);
        if (box_distance <= radius) {
          fcl::CollisionResultd collision_result;
          fcl::collide(&ball, &objects[k], collision_request, collision_result);
          if (collision_result.isCollision()) {
            colliding = true;
            continue;
          }
        }
        if (box_distance >= result.min_distance) continue;
        fcl::DistanceResultd distance_result;
        fcl::distance(&ball, &objects[k], distance_request, distance_result);
        const double centre_distance = distance_result.min_distance + radius;
        if (distance_result.min_distance >= 0.0 && centre_distance < result.min_distance) {
          result.min_distance = centre_distance;
          result.worst_time = t;
          result.worst_obstacle = static_cast<int>(k);
        }
      }
      if (colliding) {
        if (!result.collision) result.first_collision_time = t;
        result.collision = true;
        ++result.colliding_samples;
      }
    }
  }
  return result;
}

SampledContainmentResult SampleInsideHalfspaces(const trajectory::PiecewisePolynomial& trajectory,
                                                const std::vector<HalfspaceObstacle>& obstacles,
                                                double inside_tolerance,
                                                const SampledCheckOptions& options) {
  CheckCommon(trajectory, options, "SampleInsideHalfspaces");
  for (size_t k = 0; k < obstacles.size(); ++k) {
    if (obstacles[k].A.rows() != obstacles[k].b.size()) {
      throw std::invalid_argument("SampleInsideHalfspaces: obstacle " + std::to_string(k) +
                                  " has A with " + std::to_string(obstacles[k].A.rows()) +
                                  " rows and b of size " + std::to_string(obstacles[k].b.size()) +
                                  "; expected equal");
    }
  }
  if (!(inside_tolerance >= 0.0)) {
    throw std::invalid_argument("SampleInsideHalfspaces: inside_tolerance = " +
                                std::to_string(inside_tolerance) + "; expected >= 0 (metres)");
  }
  // Row norms, so the tolerance is in metres whatever the scaling of A.
  std::vector<Eigen::VectorXd> norms;
  for (const auto& o : obstacles) norms.push_back(o.A.rowwise().norm());
  SampledContainmentResult result;
  const int m = options.samples_per_piece;
  for (int j = 0; j < trajectory.num_pieces(); ++j) {
    for (int i = 0; i < m; ++i) {
      const double s = static_cast<double>(i) / (m - 1);
      const Eigen::Vector3d p = trajectory.EvaluatePiece(j, s).head<3>();
      ++result.samples;
      for (size_t k = 0; k < obstacles.size(); ++k) {
        if (obstacles[k].b.size() == 0) continue;
        const Eigen::VectorXd slack = obstacles[k].A * p - obstacles[k].b;
        const double worst = (slack.array() / norms[k].array()).maxCoeff();
        if (worst < -inside_tolerance) {
          if (!result.collision) {
            result.first_collision_time = trajectory.start_time(j) + s * trajectory.duration(j);
            result.first_collision_obstacle = static_cast<int>(k);
          }
          result.collision = true;
          ++result.colliding_samples;
          break;
        }
      }
    }
  }
  return result;
}

}  // namespace clutterfly::verification
