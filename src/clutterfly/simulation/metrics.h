#pragma once
/** @file
Flight metrics: tracking error against the plan, clearance between the vehicle's sphere and the
true (uninflated) obstacles, rotor saturation, collision. */

#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/environment/environment.h"
#include "clutterfly/simulation/flight_log.h"

namespace clutterfly::simulation {

/** Exact distance from a sphere to a set of convex obstacles. The signed clearance is
(distance from the centre to the obstacle hull) - radius; it is negative when the sphere
overlaps the obstacle (inside an obstacle, the depth below its nearest face plane is subtracted
too, so clearance keeps decreasing). Distances come from geometry::VPolytope::Closest (Wolfe's
algorithm); bounding spheres and face-plane lower bounds skip obstacles that cannot be nearer
than a given bound. */
class ObstacleClearance {
 public:
  ObstacleClearance() = default;
  /** @throws std::invalid_argument if radius is negative or an obstacle has no vertex. */
  ObstacleClearance(std::vector<environment::Obstacle> obstacles, double radius);

  struct Query {
    /** Signed clearance, metres (+infinity without obstacles). */
    double clearance{std::numeric_limits<double>::infinity()};
    /** Index of the nearest obstacle (-1 if none or all beyond the bound). */
    int obstacle{-1};
  };
  /** Clearance of a sphere at `center`. Obstacles whose clearance provably is >= `bound`
  (metres) are skipped; if all are, the result is {+infinity, -1}. */
  Query At(const Eigen::Vector3d& center,
           double bound = std::numeric_limits<double>::infinity()) const;

  bool empty() const { return obstacles_.empty(); }
  double radius() const { return radius_; }
  const std::vector<environment::Obstacle>& obstacles() const { return obstacles_; }

 private:
  std::vector<environment::Obstacle> obstacles_;
  std::vector<Eigen::Vector3d> centers_;
  std::vector<double> bounding_radii_;
  double radius_{0.0};
};

/** Summary of one flight. */
struct TrackingMetrics {
  /** Largest |p_true - p_plan|, metres, and when (seconds). */
  double max_position_error{0.0};
  double max_position_error_time{0.0};
  /** Root mean square of |p_true - p_plan| over time, metres. */
  double rms_position_error{0.0};
  /** Smallest signed clearance to the true obstacles, metres (+infinity without obstacles), when
  and to which obstacle (name; empty if none). */
  double min_clearance{std::numeric_limits<double>::infinity()};
  double min_clearance_time{0.0};
  std::string closest_obstacle;
  /** Total time with at least one rotor's duty clamped, seconds. */
  double saturation_time{0.0};
  /** True if the clearance went below zero. */
  bool collision{false};
  /** Largest true speed, m/s. */
  double peak_speed{0.0};
  /** Time covered, seconds, and number of samples. */
  double duration{0.0};
  int samples{0};
};

/** Accumulates TrackingMetrics sample by sample (used online by the simulator and offline by
ComputeMetrics()). Each sample stands for the interval since the previous one (the first for
none). */
class MetricsAccumulator {
 public:
  /** `clearance` may be null (no obstacles); it must outlive the accumulator. */
  explicit MetricsAccumulator(const ObstacleClearance* clearance = nullptr);

  void Add(double t, const Eigen::Vector3d& true_position, const Eigen::Vector3d& plan_position,
           const Eigen::Vector3d& true_velocity, bool any_rotor_saturated);

  /** The metrics so far. */
  TrackingMetrics Result() const;

 private:
  const ObstacleClearance* clearance_;
  TrackingMetrics m_;
  double sum_sq_dt_{0.0};
  double last_t_{0.0};
  bool has_last_{false};
};

/** Metrics of a logged flight (truth against reference of each sample).
@throws std::invalid_argument if sample times do not increase. */
TrackingMetrics ComputeMetrics(const FlightLog& log, const ObstacleClearance* clearance = nullptr);

}  // namespace clutterfly::simulation
