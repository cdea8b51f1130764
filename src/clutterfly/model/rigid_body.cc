#include "clutterfly/model/rigid_body.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace clutterfly::model {
namespace {

// Integration vector: p (3), v (3), q (w x y z) (4), w_B (3), rotor speeds (4).
using Vec17 = Eigen::Matrix<double, 17, 1>;

Vec17 Pack(const QuadrotorState& s) {
  Vec17 x;
  x.segment<3>(0) = s.p_W;
  x.segment<3>(3) = s.v_W;
  x(6) = s.q_WB.w();
  x(7) = s.q_WB.x();
  x(8) = s.q_WB.y();
  x(9) = s.q_WB.z();
  x.segment<3>(10) = s.w_B;
  for (int i = 0; i < 4; ++i) x(13 + i) = s.rotor_speed[i];
  return x;
}

QuadrotorState Unpack(const Vec17& x) {
  QuadrotorState s;
  s.p_W = x.segment<3>(0);
  s.v_W = x.segment<3>(3);
  s.q_WB = Eigen::Quaterniond(x(6), x(7), x(8), x(9)).normalized();
  s.w_B = x.segment<3>(10);
  for (int i = 0; i < 4; ++i) s.rotor_speed[i] = std::max(x(13 + i), 0.0);
  return s;
}

// Rigid-body part of the derivative for given squared speeds; rotor part left zero.
Vec17 BodyDerivative(const VehicleParameters& p, const Vec17& x, const Eigen::Vector4d& w2,
                     const ExternalWrench& wrench) {
  const Eigen::Quaterniond q(x(6), x(7), x(8), x(9));
  const double qn2 = q.squaredNorm();
  const Eigen::Matrix3d R = q.toRotationMatrix() / qn2;  // tolerate drift inside a step
  const Eigen::Vector3d v = x.segment<3>(3);
  const Eigen::Vector3d w = x.segment<3>(10);
  const Eigen::Vector4d tw = MixerMatrix(p) * w2;
  Vec17 d = Vec17::Zero();
  d.segment<3>(0) = v;
  Eigen::Vector3d acc = (R.col(2) * tw(0) - p.linear_drag * v + wrench.force_W) / p.mass;
  acc.z() -= p.gravity;
  d.segment<3>(3) = acc;
  // q' = 1/2 q (0, w_B).
  const Eigen::Quaterniond qd = q * Eigen::Quaterniond(0.0, w.x(), w.y(), w.z());
  d(6) = 0.5 * qd.w();
  d(7) = 0.5 * qd.x();
  d(8) = 0.5 * qd.y();
  d(9) = 0.5 * qd.z();
  const Eigen::Vector3d tau = tw.tail<3>() + wrench.moment_B;
  d.segment<3>(10) = p.inertia.llt().solve(tau - w.cross(p.inertia * w));
  return d;
}

void CheckDt(double dt) {
  if (!(std::isfinite(dt) && dt > 0.0)) {
    throw std::invalid_argument("integration step dt = " + std::to_string(dt) +
                                ": expected a finite value > 0");
  }
}

}  // namespace

QuadrotorState HoverState(const VehicleParameters& params, const Eigen::Vector3d& position,
                          double yaw) {
  QuadrotorState s;
  s.p_W = position;
  s.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  const double w = std::sqrt(HoverSquaredSpeed(params));
  s.rotor_speed = {w, w, w, w};
  return s;
}

QuadrotorState StepQuadrotor(const VehicleParameters& p, const QuadrotorState& state,
                             const RotorArray& steady, const ExternalWrench& wrench, double dt) {
  CheckDt(dt);
  const double tau = p.rotor.time_constant;
  Eigen::Vector4d target;
  for (int i = 0; i < 4; ++i) target(i) = std::sqrt(std::max(steady[i], 0.0));
  Vec17 x = Pack(state);
  if (tau <= 0.0) x.tail<4>() = target;
  auto f = [&](const Vec17& y) {
    const Eigen::Vector4d speed = y.tail<4>().cwiseMax(0.0);
    Vec17 d = BodyDerivative(p, y, speed.cwiseProduct(speed), wrench);
    if (tau > 0.0) d.tail<4>() = (target - y.tail<4>()) / tau;
    return d;
  };
  const Vec17 k1 = f(x);
  const Vec17 k2 = f(x + 0.5 * dt * k1);
  const Vec17 k3 = f(x + 0.5 * dt * k2);
  const Vec17 k4 = f(x + dt * k3);
  return Unpack(x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4));
}

QuadrotorState StepRigidBody(const VehicleParameters& p, const QuadrotorState& state,
                             const std::function<RotorArray(double)>& squared_speeds, double t,
                             const ExternalWrench& wrench, double dt) {
  CheckDt(dt);
  auto input = [&](double time) {
    const RotorArray a = squared_speeds(time);
    return Eigen::Vector4d(a[0], a[1], a[2], a[3]);
  };
  const Eigen::Vector4d u0 = input(t), u1 = input(t + 0.5 * dt), u2 = input(t + dt);
  const Vec17 x = Pack(state);
  const Vec17 k1 = BodyDerivative(p, x, u0, wrench);
  const Vec17 k2 = BodyDerivative(p, x + 0.5 * dt * k1, u1, wrench);
  const Vec17 k3 = BodyDerivative(p, x + 0.5 * dt * k2, u1, wrench);
  const Vec17 k4 = BodyDerivative(p, x + dt * k3, u2, wrench);
  QuadrotorState out = Unpack(x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4));
  for (int i = 0; i < 4; ++i) out.rotor_speed[i] = std::sqrt(std::max(u2(i), 0.0));
  return out;
}

Eigen::Vector3d StateRpy(const QuadrotorState& state) {
  return RpyFromRotation(state.q_WB.toRotationMatrix());
}

}  // namespace clutterfly::model
