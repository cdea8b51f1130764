#pragma once
/** @file
The model whose predicted motion system identification fits to a log: the rigid body of
Landry et al. eq. (3)-(5) (world z up, "+" rotors, as model/rigid_body.h) with first-order lag on
the rotor speeds, integrated with classical RK4 from a segment's initial state under the logged
motor commands (zero-order hold). Templated on the scalar so that Ceres' automatic
differentiation (ceres::Jet) differentiates through the whole integration, the identified
parameters included.

The rotor lag is integrated exactly: over a step of length h with steady speed s = sqrt(command),
w(t + h) = s + (w(t) - s) exp(-h / tau); the rigid body's RK4 stages use w at t, t + h/2, t + h.
model::StepQuadrotor() integrates the same equations with the lag inside RK4; the two agree to
the RK4 truncation error (tests check this). */

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>

#include "clutterfly/model/vehicle.h"

namespace clutterfly::sysid {

/** One step of a prediction plan. */
struct PredictionStep {
  /** Step length, seconds; > 0. */
  double dt{0.0};
  /** Steady-state squared rotor speeds held over the step, u^2 (>= 0). */
  Eigen::Vector4d command{Eigen::Vector4d::Zero()};
  /** Node reached at the end of the step (index into the segment's nodes), or -1 for a
  substep. */
  int node{-1};
};

/** The input schedule of one segment. */
struct PredictionPlan {
  /** The rotors start the warm-up at the steady state of this command (u^2). */
  Eigen::Vector4d warmup_initial_command{Eigen::Vector4d::Zero()};
  /** Steps before the segment start over which only the rotor lag runs, so that the rotor
  speeds at the segment start follow from the logged commands (they are not measured). */
  std::vector<PredictionStep> warmup;
  /** Steps from the segment start (node 0) on. */
  std::vector<PredictionStep> steps;
  /** Number of nodes (node 0 is the segment start). */
  int num_nodes{1};
};

/** The parameters that vary in a fit, as scalars of type T; the rest come from a
model::VehicleParameters (arm length, gravity, drag, off-diagonal inertia). */
template <typename T>
struct PlantCoefficients {
  T kf{0.0};    ///< N/u^2
  T km{0.0};    ///< N m/u^2
  T ixx{0.0};   ///< kg m^2
  T iyy{0.0};   ///< kg m^2
  T izz{0.0};   ///< kg m^2
  T tau{0.0};   ///< motor time constant, s (ignored when instant_motors)
  T mass{0.0};  ///< kg
  /** True when the motors have no lag (time constant held at 0). */
  bool instant_motors{false};
};

/** The coefficients of a vehicle as doubles. */
PlantCoefficients<double> CoefficientsOf(const model::VehicleParameters& params);

/** Body state inside the predictor. */
template <typename T>
struct BodyState {
  Eigen::Matrix<T, 3, 1> p_W{Eigen::Matrix<T, 3, 1>::Zero()};  ///< m
  Eigen::Matrix<T, 3, 1> v_W{Eigen::Matrix<T, 3, 1>::Zero()};  ///< m/s
  /** Body-to-world quaternion (w, x, y, z), kept at unit norm. */
  Eigen::Matrix<T, 4, 1> q_WB{T(1.0), T(0.0), T(0.0), T(0.0)};
  Eigen::Matrix<T, 3, 1> w_B{Eigen::Matrix<T, 3, 1>::Zero()};  ///< rad/s
};

namespace internal {

template <typename T>
struct Derivative {
  Eigen::Matrix<T, 3, 1> p, v;
  Eigen::Matrix<T, 4, 1> q;
  Eigen::Matrix<T, 3, 1> w;
};

template <typename T>
Derivative<T> BodyDerivative(const BodyState<T>& s, const Eigen::Matrix<T, 4, 1>& w2,
                             const PlantCoefficients<T>& c, const Eigen::Matrix<T, 3, 3>& I,
                             const Eigen::Matrix<T, 3, 3>& I_inv, double arm, double gravity,
                             double drag) {
  const T qw = s.q_WB(0), qx = s.q_WB(1), qy = s.q_WB(2), qz = s.q_WB(3);
  const T n2 = qw * qw + qx * qx + qy * qy + qz * qz;
  // Third column of R(q) / |q|^2 (homogeneous form: tolerates norm drift inside a step).
  Eigen::Matrix<T, 3, 1> zb(T(2.0) * (qx * qz + qw * qy), T(2.0) * (qy * qz - qw * qx),
                            qw * qw - qx * qx - qy * qy + qz * qz);
  zb /= n2;
  const T thrust = c.kf * (w2(0) + w2(1) + w2(2) + w2(3));
  Derivative<T> d;
  d.p = s.v_W;
  d.v = zb * (thrust / c.mass) - s.v_W * (T(drag) / c.mass);
  d.v(2) -= T(gravity);
  const Eigen::Matrix<T, 3, 1>& w = s.w_B;
  // q' = 1/2 q (x) (0, w).
  d.q(0) = T(-0.5) * (qx * w(0) + qy * w(1) + qz * w(2));
  d.q(1) = T(0.5) * (qw * w(0) + qy * w(2) - qz * w(1));
  d.q(2) = T(0.5) * (qw * w(1) + qz * w(0) - qx * w(2));
  d.q(3) = T(0.5) * (qw * w(2) + qx * w(1) - qy * w(0));
  const T fl = c.kf * T(arm);
  Eigen::Matrix<T, 3, 1> tau(fl * (w2(1) - w2(3)), fl * (w2(2) - w2(0)),
                             c.km * (w2(0) - w2(1) + w2(2) - w2(3)));
  d.w = I_inv * (tau - w.cross(I * w));
  return d;
}

template <typename T>
BodyState<T> Add(const BodyState<T>& s, const Derivative<T>& d, const T& h) {
  BodyState<T> o;
  o.p_W = s.p_W + d.p * h;
  o.v_W = s.v_W + d.v * h;
  o.q_WB = s.q_WB + d.q * h;
  o.w_B = s.w_B + d.w * h;
  return o;
}

}  // namespace internal

/** Integrates the segment described by `plan` from `initial` (at node 0) and calls
`on_node(node, state)` at node 0 and at the end of every step that reaches a node.
`fixed` supplies arm length, gravity, linear drag and the off-diagonal inertia. */
template <typename T, typename OnNode>
void PredictSegment(const PredictionPlan& plan, const model::VehicleParameters& fixed,
                    const PlantCoefficients<T>& c, const BodyState<T>& initial,
                    OnNode&& on_node) {
  using std::exp;
  using std::sqrt;
  Eigen::Matrix<T, 3, 3> I = fixed.inertia.template cast<T>();
  I(0, 0) = c.ixx;
  I(1, 1) = c.iyy;
  I(2, 2) = c.izz;
  const Eigen::Matrix<T, 3, 3> I_inv = I.inverse();
  const double arm = fixed.arm_length, gravity = fixed.gravity, drag = fixed.linear_drag;

  // Rotor speeds (not squared), advanced exactly under a held command.
  Eigen::Matrix<T, 4, 1> rotor;
  for (int i = 0; i < 4; ++i) rotor(i) = T(std::sqrt(std::max(plan.warmup_initial_command(i), 0.0)));
  auto decay = [&](double h) -> T {
    if (c.instant_motors) return T(0.0);
    return exp(T(-h) / c.tau);
  };
  for (const PredictionStep& st : plan.warmup) {
    const T a = decay(st.dt);
    for (int i = 0; i < 4; ++i) {
      const T target = T(std::sqrt(std::max(st.command(i), 0.0)));
      rotor(i) = target + (rotor(i) - target) * a;
    }
  }

  BodyState<T> s = initial;
  on_node(0, s);
  for (const PredictionStep& st : plan.steps) {
    const T a_half = decay(0.5 * st.dt);
    const T a_full = a_half * a_half;
    Eigen::Matrix<T, 4, 1> w2_0, w2_h, w2_1, next;
    for (int i = 0; i < 4; ++i) {
      const T target = T(std::sqrt(std::max(st.command(i), 0.0)));
      const T r_h = target + (rotor(i) - target) * a_half;
      next(i) = target + (rotor(i) - target) * a_full;
      w2_0(i) = rotor(i) * rotor(i);
      w2_h(i) = r_h * r_h;
      w2_1(i) = next(i) * next(i);
    }
    const T h(st.dt);
    const T h2(0.5 * st.dt);
    const auto k1 = internal::BodyDerivative(s, w2_0, c, I, I_inv, arm, gravity, drag);
    const auto k2 = internal::BodyDerivative(internal::Add(s, k1, h2), w2_h, c, I, I_inv, arm,
                                             gravity, drag);
    const auto k3 = internal::BodyDerivative(internal::Add(s, k2, h2), w2_h, c, I, I_inv, arm,
                                             gravity, drag);
    const auto k4 = internal::BodyDerivative(internal::Add(s, k3, h), w2_1, c, I, I_inv, arm,
                                             gravity, drag);
    const T sixth = h / T(6.0);
    s.p_W += (k1.p + T(2.0) * k2.p + T(2.0) * k3.p + k4.p) * sixth;
    s.v_W += (k1.v + T(2.0) * k2.v + T(2.0) * k3.v + k4.v) * sixth;
    s.q_WB += (k1.q + T(2.0) * k2.q + T(2.0) * k3.q + k4.q) * sixth;
    s.w_B += (k1.w + T(2.0) * k2.w + T(2.0) * k3.w + k4.w) * sixth;
    s.q_WB /= sqrt(s.q_WB.squaredNorm());
    rotor = next;
    if (st.node >= 0) on_node(st.node, s);
  }
}

}  // namespace clutterfly::sysid
