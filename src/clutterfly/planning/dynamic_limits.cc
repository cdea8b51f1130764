#include "clutterfly/planning/dynamic_limits.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>
#include <sstream>
#include <stdexcept>

#include "clutterfly/trajectory/bernstein.h"

namespace clutterfly::planning {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kUnit = std::numeric_limits<double>::epsilon() / 2;
/** Subdivisions per piece and quantity at most; past it the bound is reported as it stands
(still rigorous, possibly looser than the tolerance). */
constexpr int kMaxSplits = 4000;

/** Over the convex hull of the rows of a vector polynomial's control points, an upper bound of
a quantity q (`hull_bound`), and its value at one point (`value`). For a q whose sublevel sets
are convex (a norm, the tilt angle up to pi/2) the hull bound is its maximum over the control
points. */
struct Quantity {
  std::function<double(const Eigen::MatrixXd&)> hull_bound;
  std::function<double(const Eigen::VectorXd&)> value;
};

struct Interval {
  Eigen::MatrixXd points;  // control points on the sub-interval
  double upper;
  double allowance;
  bool operator<(const Interval& o) const { return upper < o.upper; }
};

/** Rigorous upper bound of max over s in [0, 1] of q(p(s)), refined by best-first de Casteljau
subdivision until it is within `tolerance` of a value q attains (or kMaxSplits). Each split's
rounding (one per average, (d+1) u max|c| per level) is carried as an allowance that widens the
hull bound through `sensitivity` (the bound's Lipschitz constant in the control points' entries,
1 for a norm of the points). */
double ProvenMaximum(const Eigen::MatrixXd& control_points, const Quantity& q, double tolerance,
                     double sensitivity) {
  const int d = static_cast<int>(control_points.rows()) - 1;
  const double scale = control_points.cwiseAbs().maxCoeff();
  const double step_error = (d + 1) * 2 * kUnit * std::max(scale, 1e-300);
  double attained = std::max(q.value(control_points.row(0).transpose()),
                             q.value(control_points.row(d).transpose()));
  std::priority_queue<Interval> open;
  open.push({control_points, q.hull_bound(control_points), 0.0});
  for (int splits = 0; splits < kMaxSplits; ++splits) {
    const Interval top = open.top();
    if (top.upper + sensitivity * top.allowance - attained <= tolerance) break;
    open.pop();
    const trajectory::BernsteinSplit halves = trajectory::SplitBernstein(top.points, 0.5);
    const double allowance = top.allowance + step_error;
    for (const Eigen::MatrixXd* half : {&halves.left, &halves.right}) {
      attained = std::max(attained, q.value(half->row(d).transpose()));
      open.push({*half, q.hull_bound(*half), allowance});
    }
  }
  const Interval& top = open.top();
  return std::max(attained, top.upper + sensitivity * top.allowance);
}

double MaxRowNorm(const Eigen::MatrixXd& P) { return P.rowwise().norm().maxCoeff(); }

/** Tilt of a thrust vector: its angle from +z (pi/2 and more when it points down or level). */
double Tilt(const Eigen::VectorXd& f) { return std::atan2(f.head<2>().norm(), f(2)); }

std::string Num(double v) {
  std::ostringstream out;
  out.precision(4);
  out << v;
  return out.str();
}

}  // namespace

void ValidateDynamicLimits(const DynamicLimits& l) {
  auto positive = [](double v, const char* field) {
    if (std::isnan(v) || !(v > 0.0)) {
      throw std::invalid_argument(std::string("DynamicLimits::") + field + " is " + Num(v) +
                                  "; expected a positive number (or infinity: no limit)");
    }
  };
  positive(l.gravity, "gravity");
  if (!std::isfinite(l.gravity)) throw std::invalid_argument("DynamicLimits::gravity must be finite");
  positive(l.max_speed, "max_speed");
  positive(l.max_acceleration, "max_acceleration");
  positive(l.max_thrust, "max_thrust");
  positive(l.max_jerk, "max_jerk");
  positive(l.max_body_rate, "max_body_rate");
  if (std::isnan(l.max_tilt) || !(l.max_tilt > 0.0)) {
    throw std::invalid_argument("DynamicLimits::max_tilt is " + Num(l.max_tilt) +
                                "; expected an angle in (0, pi/2] radians (or infinity)");
  }
  if (std::isfinite(l.max_tilt) && l.max_tilt > M_PI / 2) {
    throw std::invalid_argument("DynamicLimits::max_tilt is " + Num(l.max_tilt) +
                                " rad; expected at most pi/2 (the thrust must point up)");
  }
  if (std::isnan(l.min_thrust) || l.min_thrust < 0.0 || !std::isfinite(l.min_thrust)) {
    throw std::invalid_argument("DynamicLimits::min_thrust is " + Num(l.min_thrust) +
                                "; expected a finite number >= 0 (m/s^2)");
  }
  if (l.min_thrust >= l.gravity) {
    throw std::invalid_argument("DynamicLimits::min_thrust is " + Num(l.min_thrust) +
                                " m/s^2, at or above gravity " + Num(l.gravity) +
                                ": the vehicle could not hold hover");
  }
  if (std::isfinite(l.max_body_rate) && !(l.min_thrust > 0.0)) {
    throw std::invalid_argument("DynamicLimits::max_body_rate is " + Num(l.max_body_rate) +
                                " rad/s but min_thrust is 0: the body rate is bounded through the "
                                "thrust floor (|omega_xy| <= |j| / |f|), which needs min_thrust > 0");
  }
  if (l.max_thrust <= l.gravity) {
    throw std::invalid_argument("DynamicLimits::max_thrust is " + Num(l.max_thrust) +
                                " m/s^2, at or below gravity " + Num(l.gravity) +
                                ": the vehicle could not hold hover");
  }
}

DynamicLimitsReport ProveDynamicLimits(const trajectory::PiecewisePolynomial& trajectory,
                                       const DynamicLimits& limits, double tolerance) {
  if (trajectory.empty() || trajectory.dim() < 3) {
    throw std::invalid_argument("ProveDynamicLimits: expected a trajectory with at least one piece "
                                "and 3 outputs");
  }
  if (!(tolerance > 0.0) || !std::isfinite(tolerance)) {
    throw std::invalid_argument("ProveDynamicLimits: tolerance must be positive, got " + Num(tolerance));
  }
  ValidateDynamicLimits(limits);
  DynamicLimitsReport r;
  r.limits = limits;
  r.min_thrust = kInf;
  const Quantity norm{MaxRowNorm, [](const Eigen::VectorXd& x) { return x.norm(); }};
  // |f| >= u.f for the unit direction u of f at the middle control point: a lower bound of the
  // norm over the hull (as a maximum of its negation).
  const Quantity neg_norm{[](const Eigen::MatrixXd& F) {
                            const Eigen::RowVector3d mid = F.row(F.rows() / 2);
                            if (mid.norm() == 0.0) return 0.0;
                            return -std::max(0.0, (F * (mid / mid.norm()).transpose()).minCoeff());
                          },
                          [](const Eigen::VectorXd& f) { return -f.norm(); }};
  // The cone {f : tilt(f) <= theta} is convex for theta <= pi/2, so over the hull the tilt is
  // at most the largest tilt of a control point.
  const Quantity tilt{[](const Eigen::MatrixXd& F) {
                        double m = 0.0;
                        for (int i = 0; i < F.rows(); ++i) m = std::max(m, Tilt(F.row(i).transpose()));
                        // Past pi/2 the cone is not convex: the hull may point anywhere.
                        return m > M_PI / 2 ? M_PI : m;
                      },
                      Tilt};
  for (int j = 0; j < trajectory.num_pieces(); ++j) {
    const double T = trajectory.duration(j);
    const Eigen::MatrixXd P = trajectory.control_points(j).leftCols(3);
    const int d = static_cast<int>(P.rows()) - 1;
    if (d >= 1) {
      const Eigen::MatrixXd V = trajectory::BernsteinDerivative(P, 1) / T;
      const double vs = std::max(1.0, MaxRowNorm(V));
      r.max_speed = std::max(r.max_speed, ProvenMaximum(V, norm, tolerance * vs, 1.0));
    }
    Eigen::MatrixXd F;
    if (d >= 2) {
      const Eigen::MatrixXd A = trajectory::BernsteinDerivative(P, 2) / (T * T);
      const double as = std::max(1.0, MaxRowNorm(A));
      r.max_acceleration = std::max(r.max_acceleration, ProvenMaximum(A, norm, tolerance * as, 1.0));
      F = A;
    } else {
      F = Eigen::MatrixXd::Zero(1, 3);
    }
    F.col(2).array() += limits.gravity;  // Bernstein coefficients of a + g e_z
    const double fs = std::max(1.0, MaxRowNorm(F));
    r.max_thrust = std::max(r.max_thrust, ProvenMaximum(F, norm, tolerance * fs, 1.0));
    r.min_thrust = std::min(r.min_thrust, -ProvenMaximum(F, neg_norm, tolerance * fs, 1.0));
    // The angle moves by at most allowance / |f|; |f| >= the proven floor.
    const double floor = std::max(r.min_thrust, 1e-9);
    r.max_tilt = std::max(r.max_tilt, ProvenMaximum(F, tilt, tolerance, 1.0 / floor));
    if (d >= 3) {
      const Eigen::MatrixXd J = trajectory::BernsteinDerivative(P, 3) / (T * T * T);
      const double js = std::max(1.0, MaxRowNorm(J));
      r.max_jerk = std::max(r.max_jerk, ProvenMaximum(J, norm, tolerance * js, 1.0));
    }
    if (trajectory.dim() >= 4 && d >= 1) {
      const Eigen::MatrixXd Y = trajectory::BernsteinDerivative(trajectory.control_points(j).col(3), 1) / T;
      const double ys = std::max(1.0, Y.cwiseAbs().maxCoeff());
      r.max_yaw_rate = std::max(r.max_yaw_rate, ProvenMaximum(Y, norm, tolerance * ys, 1.0));
    }
  }
  // |omega|^2 = |dz_b/dt|^2 + r^2 with |dz_b/dt| <= W = max|j| / min|f| and, in the flatness
  // map's heading convention (x_b along y_c x z_b), |r| <= max|psi'| / cos(tilt) + W tan(tilt)
  // (header); each bound rigorous, rounded up. No bound once the tilt may reach pi/2.
  if (r.min_thrust > 0.0 && r.max_tilt < M_PI / 2) {
    const double xy = r.max_jerk / r.min_thrust;
    const double c = std::cos(r.max_tilt), t = std::tan(r.max_tilt);
    const double yaw = r.max_yaw_rate / c + xy * t;
    r.max_body_rate = std::hypot(xy, yaw) * (1.0 + 16 * kUnit);
  } else if (r.min_thrust > 0.0 && r.max_jerk == 0.0 && r.max_yaw_rate == 0.0) {
    r.max_body_rate = 0.0;
  } else {
    r.max_body_rate = r.max_jerk > 0.0 || r.max_yaw_rate > 0.0 ? kInf : 0.0;
  }
  std::ostringstream out;
  std::string exceeded;
  auto check = [&](bool ok, const std::string& what) {
    if (!ok && exceeded.empty()) exceeded = what;
  };
  check(r.max_speed <= limits.max_speed,
        "speed up to " + Num(r.max_speed) + " m/s exceeds max_speed " + Num(limits.max_speed));
  check(r.max_acceleration <= limits.max_acceleration,
        "acceleration up to " + Num(r.max_acceleration) + " m/s^2 exceeds max_acceleration " +
            Num(limits.max_acceleration));
  check(r.max_thrust <= limits.max_thrust, "thrust up to " + Num(r.max_thrust) +
                                               " m/s^2 exceeds max_thrust " + Num(limits.max_thrust));
  check(r.min_thrust >= limits.min_thrust, "thrust down to " + Num(r.min_thrust) +
                                               " m/s^2 is below min_thrust " + Num(limits.min_thrust));
  check(r.max_tilt <= limits.max_tilt, "tilt up to " + Num(r.max_tilt) +
                                           " rad exceeds max_tilt " + Num(limits.max_tilt));
  check(r.max_jerk <= limits.max_jerk, "jerk up to " + Num(r.max_jerk) + " m/s^3 exceeds max_jerk " +
                                          Num(limits.max_jerk));
  check(r.max_body_rate <= limits.max_body_rate, "body rate up to " + Num(r.max_body_rate) +
                                                     " rad/s exceeds max_body_rate " + Num(limits.max_body_rate));
  r.within = exceeded.empty();
  if (r.within) {
    out << "within limits: speed <= " << Num(r.max_speed) << " m/s, acceleration <= "
        << Num(r.max_acceleration) << " m/s^2, thrust in [" << Num(r.min_thrust) << ", "
        << Num(r.max_thrust) << "] m/s^2, tilt <= " << Num(r.max_tilt) << " rad, jerk <= "
        << Num(r.max_jerk) << " m/s^3, body rate <= " << Num(r.max_body_rate) << " rad/s";
  } else {
    out << "limit exceeded: " << exceeded;
  }
  r.summary = out.str();
  return r;
}

namespace {

trajectory::PiecewisePolynomial Scaled(const trajectory::PiecewisePolynomial& t, double k) {
  std::vector<double> durations = t.durations();
  for (double& d : durations) d *= k;
  return trajectory::PiecewisePolynomial(durations, t.all_control_points());
}

/** The first limit a report exceeds, in the order of the summary. */
std::string Exceeded(const DynamicLimitsReport& r) {
  const DynamicLimits& l = r.limits;
  if (r.max_speed > l.max_speed) return "max_speed";
  if (r.max_acceleration > l.max_acceleration) return "max_acceleration";
  if (r.max_thrust > l.max_thrust) return "max_thrust";
  if (r.min_thrust < l.min_thrust) return "min_thrust";
  if (r.max_tilt > l.max_tilt) return "max_tilt";
  if (r.max_jerk > l.max_jerk) return "max_jerk";
  if (r.max_body_rate > l.max_body_rate) return "max_body_rate";
  return "";
}

}  // namespace

UniformRetime FastestUniformRetime(const trajectory::PiecewisePolynomial& trajectory,
                                   const DynamicLimits& limits, double tolerance) {
  UniformRetime out;
  const DynamicLimitsReport unit = ProveDynamicLimits(trajectory, limits, tolerance);
  const bool any = std::isfinite(limits.max_speed) || std::isfinite(limits.max_acceleration) ||
                   std::isfinite(limits.max_thrust) || limits.min_thrust > 0.0 ||
                   std::isfinite(limits.max_tilt) || std::isfinite(limits.max_jerk) ||
                   std::isfinite(limits.max_body_rate);
  if (!any) {
    out.trajectory = trajectory;
    out.report = unit;
    return out;
  }
  // Exact scaling laws for the two kinematic bounds.
  double k = 0.0;
  if (std::isfinite(limits.max_speed) && unit.max_speed > 0.0) {
    k = std::max(k, unit.max_speed / limits.max_speed);
    out.binding = "max_speed";
  }
  if (std::isfinite(limits.max_acceleration) && unit.max_acceleration > 0.0) {
    const double ka = std::sqrt(unit.max_acceleration / limits.max_acceleration);
    if (ka > k) out.binding = "max_acceleration";
    k = std::max(k, ka);
  }
  if (std::isfinite(limits.max_jerk) && unit.max_jerk > 0.0) {
    const double kj = std::cbrt(unit.max_jerk / limits.max_jerk);
    if (kj > k) out.binding = "max_jerk";
    k = std::max(k, kj);
  }
  if (!(k > 0.0)) k = 1.0;
  auto prove = [&](double scale) { return ProveDynamicLimits(Scaled(trajectory, scale), limits, tolerance); };
  DynamicLimitsReport at = prove(k);
  // The bounds are recomputed at each scale: nudge past rounding where the exact law binds.
  for (int nudge = 0; nudge < 8 && !Exceeded(at).empty() &&
                      (Exceeded(at) == "max_speed" || Exceeded(at) == "max_acceleration" ||
                       Exceeded(at) == "max_jerk");
       ++nudge) {
    k *= 1.0 + 1e-9 * (1 << nudge);
    at = prove(k);
  }
  if (!at.within) {
    // Thrust, tilt or body rate: grow until they hold, then bisect back.
    out.binding = Exceeded(at);
    double lo = k, hi = 2.0 * k;
    DynamicLimitsReport at_hi = prove(hi);
    for (int doubling = 0; !at_hi.within && doubling < 60; ++doubling) {
      lo = hi;
      hi *= 2.0;
      at_hi = prove(hi);
    }
    if (!at_hi.within) {
      throw std::logic_error("FastestUniformRetime: no time scale meets the limits (" + at_hi.summary +
                             "); the limits should have been rejected by ValidateDynamicLimits");
    }
    DynamicLimitsReport at_lo = at;
    while (hi - lo > 1e-6 * hi) {
      const double mid = 0.5 * (lo + hi);
      DynamicLimitsReport m = prove(mid);
      if (m.within) {
        hi = mid;
        at_hi = std::move(m);
      } else {
        lo = mid;
        at_lo = std::move(m);
      }
    }
    // The limit that binds is the one exceeded just below the scale found.
    out.binding = Exceeded(at_lo);
    k = hi;
    at = std::move(at_hi);
  }
  out.scale = k;
  out.trajectory = Scaled(trajectory, k);
  out.report = std::move(at);
  return out;
}

}  // namespace clutterfly::planning
