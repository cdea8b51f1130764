#include "clutterfly/simulation/metrics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace clutterfly::simulation {

ObstacleClearance::ObstacleClearance(std::vector<environment::Obstacle> obstacles, double radius)
    : obstacles_(std::move(obstacles)), radius_(radius) {
  if (!(std::isfinite(radius) && radius >= 0.0)) {
    throw std::invalid_argument("ObstacleClearance: radius = " + std::to_string(radius) +
                                ": expected a finite value >= 0");
  }
  for (const environment::Obstacle& o : obstacles_) {
    if (o.hull.num_vertices() == 0) {
      throw std::invalid_argument("ObstacleClearance: obstacle '" + o.name + "' has no vertex");
    }
    const Eigen::Vector3d c = o.hull.Centroid();
    double r = 0.0;
    for (int i = 0; i < o.hull.num_vertices(); ++i) r = std::max(r, (o.hull.vertices().col(i) - c).norm());
    centers_.push_back(c);
    bounding_radii_.push_back(r);
  }
}

ObstacleClearance::Query ObstacleClearance::At(const Eigen::Vector3d& x, double bound) const {
  Query best;
  double limit = bound;
  for (size_t i = 0; i < obstacles_.size(); ++i) {
    // Lower bounds on the centre's distance: the bounding sphere and the face planes (unit rows;
    // the largest plane violation is negative exactly when x is inside).
    const geometry::HPolytope& H = obstacles_[i].halfspaces;
    const double plane =
        H.num_faces() > 0 ? H.MaxViolation(x) : -std::numeric_limits<double>::infinity();
    const double lower = std::max((x - centers_[i]).norm() - bounding_radii_[i], plane) - radius_;
    if (lower >= limit) continue;
    // Inside: minus the depth below the nearest face plane; outside: the exact hull distance.
    const double d =
        (H.num_faces() > 0 && plane <= 0.0) ? plane : obstacles_[i].hull.Closest(x).distance;
    const double c = d - radius_;
    if (c < best.clearance) {
      best.clearance = c;
      best.obstacle = static_cast<int>(i);
      limit = std::min(limit, c);
    }
  }
  return best;
}

MetricsAccumulator::MetricsAccumulator(const ObstacleClearance* clearance)
    : clearance_(clearance) {}

void MetricsAccumulator::Add(double t, const Eigen::Vector3d& p, const Eigen::Vector3d& plan,
                             const Eigen::Vector3d& v, bool saturated) {
  const double e = (p - plan).norm();
  const double dt = has_last_ ? t - last_t_ : 0.0;
  if (m_.samples == 0 || e > m_.max_position_error) {
    m_.max_position_error = e;
    m_.max_position_error_time = t;
  }
  sum_sq_dt_ += e * e * dt;
  if (saturated) m_.saturation_time += dt;
  m_.peak_speed = std::max(m_.peak_speed, v.norm());
  if (clearance_ != nullptr && !clearance_->empty()) {
    const ObstacleClearance::Query q = clearance_->At(p, m_.min_clearance);
    if (q.obstacle >= 0 && q.clearance < m_.min_clearance) {
      m_.min_clearance = q.clearance;
      m_.min_clearance_time = t;
      m_.closest_obstacle = clearance_->obstacles()[q.obstacle].name;
    }
    if (m_.min_clearance < 0.0) m_.collision = true;
  }
  if (has_last_) m_.duration += dt;
  ++m_.samples;
  last_t_ = t;
  has_last_ = true;
}

TrackingMetrics MetricsAccumulator::Result() const {
  TrackingMetrics out = m_;
  out.rms_position_error =
      m_.duration > 0.0 ? std::sqrt(sum_sq_dt_ / m_.duration) : m_.max_position_error;
  return out;
}

TrackingMetrics ComputeMetrics(const FlightLog& log, const ObstacleClearance* clearance) {
  MetricsAccumulator acc(clearance);
  for (size_t i = 0; i < log.samples.size(); ++i) {
    const FlightSample& s = log.samples[i];
    if (i > 0 && !(s.time > log.samples[i - 1].time)) {
      throw std::invalid_argument("ComputeMetrics: sample " + std::to_string(i) + " time " +
                                  std::to_string(s.time) + " does not increase");
    }
    const bool sat = s.saturated[0] || s.saturated[1] || s.saturated[2] || s.saturated[3];
    acc.Add(s.time, s.truth.position, s.reference.position, s.truth.velocity, sat);
  }
  return acc.Result();
}

}  // namespace clutterfly::simulation
