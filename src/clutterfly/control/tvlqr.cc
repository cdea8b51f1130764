#include "clutterfly/control/tvlqr.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "clutterfly/model/rotation.h"

namespace clutterfly::control {
namespace {

using Mat12 = Eigen::Matrix<double, 12, 12>;
using Mat7x12 = Eigen::Matrix<double, 7, 12>;

void CheckOptions(const TvlqrOptions& o) {
  for (int i = 0; i < 12; ++i) {
    if (!(std::isfinite(o.q_diagonal(i)) && o.q_diagonal(i) >= 0.0)) {
      throw std::invalid_argument("TvlqrOptions::q_diagonal(" + std::to_string(i) +
                                  ") = " + std::to_string(o.q_diagonal(i)) + ": expected >= 0");
    }
  }
  for (int i = 0; i < 7; ++i) {
    if (!(std::isfinite(o.r_diagonal(i)) && o.r_diagonal(i) > 0.0)) {
      throw std::invalid_argument("TvlqrOptions::r_diagonal(" + std::to_string(i) +
                                  ") = " + std::to_string(o.r_diagonal(i)) + ": expected > 0");
    }
  }
  if (!(std::isfinite(o.step) && o.step > 0.0)) {
    throw std::invalid_argument("TvlqrOptions::step = " + std::to_string(o.step) +
                                ": expected > 0");
  }
  if (!(std::isfinite(o.model_voltage) && o.model_voltage >= 0.0)) {
    throw std::invalid_argument("TvlqrOptions::model_voltage = " +
                                std::to_string(o.model_voltage) +
                                ": expected >= 0 (0: nominal voltage)");
  }
  if (o.terminal_cost.size() != 0) {
    if (o.terminal_cost.rows() != 12 || o.terminal_cost.cols() != 12) {
      throw std::invalid_argument("TvlqrOptions::terminal_cost: expected 12 x 12, got " +
                                  std::to_string(o.terminal_cost.rows()) + " x " +
                                  std::to_string(o.terminal_cost.cols()));
    }
    if (!o.terminal_cost.allFinite() ||
        (o.terminal_cost - o.terminal_cost.transpose()).cwiseAbs().maxCoeff() >
            1e-9 * std::max(1.0, o.terminal_cost.cwiseAbs().maxCoeff())) {
      throw std::invalid_argument("TvlqrOptions::terminal_cost: expected a finite symmetric matrix");
    }
  }
}

}  // namespace

StateVector DefaultTvlqrStateWeights() {
  StateVector q;
  q << 5000, 5000, 5000, 10, 10, 10, 100, 100, 100, 0.1, 0.1, 0.1;
  return q;
}

InputVector DefaultTvlqrInputWeights() {
  InputVector r;
  r << 300, 300, 300, 1, 1, 1, 0.2;
  return r;
}

StateVector StateError(const StateVector& x, const StateVector& x0) {
  StateVector e = x - x0;
  for (int i = 3; i < 6; ++i) e(i) = model::WrapAngle(e(i));
  return e;
}

TvlqrController::TvlqrController(const trajectory::PiecewisePolynomial& trajectory,
                                 const model::VehicleParameters& params,
                                 const TvlqrOptions& options)
    : sampler_(trajectory),
      params_(params),
      flatness_options_(options.flatness),
      voltage_(options.model_voltage > 0.0 ? options.model_voltage
                                           : params.duty_map.nominal_voltage),
      duration_(sampler_.total_duration()) {}

TvlqrNominal TvlqrController::NominalAt(double t) const {
  TvlqrNominal n;
  n.flat = flatness::FlatStateAt(sampler_, t, params_, flatness_options_);
  n.x = n.flat.StateVector();
  n.u = NominalAttitudeCommand(params_, n.flat, voltage_);
  return n;
}

TvlqrController TvlqrController::Synthesize(const trajectory::PiecewisePolynomial& trajectory,
                                            const model::VehicleParameters& params,
                                            const TvlqrOptions& options) {
  CheckOptions(options);
  model::ValidateVehicle(params);
  TvlqrController c(trajectory, params, options);
  const Mat12 Q = options.q_diagonal.asDiagonal();
  const InputVector r_inv = options.r_diagonal.cwiseInverse();

  auto linearize = [&](double t) {
    const TvlqrNominal n = c.NominalAt(t);
    return LinearizeCascade(c.params_, n.x, n.u.ToVector(), c.voltage_);
  };

  // Infinite-horizon LQR at the final hover (t beyond t_f: hover at the end point).
  const double t_end = c.duration_;
  {
    const TvlqrNominal hover = c.NominalAt(t_end + 1.0);
    const CascadeLinearization lin =
        LinearizeCascade(c.params_, hover.x, hover.u.ToVector(), c.voltage_);
    c.final_lqr_ = LinearQuadraticRegulator(lin.A, lin.B, Q, Eigen::MatrixXd(options.r_diagonal.asDiagonal()),
                                            options.care);
    if (!c.final_lqr_.converged) {
      std::ostringstream msg;
      msg << "TvlqrController::Synthesize: the infinite-horizon LQR at the final hover did not "
             "converge (CARE residual "
          << c.final_lqr_.residual << ", closed-loop max real part "
          << c.final_lqr_.closed_loop_max_real
          << "); check the attitude-controller gains and the weights";
      throw std::runtime_error(msg.str());
    }
  }
  Mat12 S = options.terminal_cost.size() ? Mat12(options.terminal_cost) : Mat12(c.final_lqr_.S);

  const int n = std::max(1, static_cast<int>(std::ceil(t_end / options.step - 1e-9)));
  const double h = t_end / n;
  c.times_.resize(n + 1);
  c.gains_.resize(n + 1);
  c.costs_.resize(n + 1);
  for (int k = 0; k <= n; ++k) c.times_[k] = k * h;

  auto rhs = [&](const Mat12& Sk, const CascadeLinearization& lin) {
    const Eigen::Matrix<double, 7, 12> BtS = lin.B.transpose() * Sk;
    const Mat12 SA = Sk * lin.A;
    Mat12 d = Q + SA + SA.transpose() - BtS.transpose() * r_inv.asDiagonal() * BtS;
    return d;
  };
  auto gain = [&](const Mat12& Sk, const CascadeLinearization& lin) {
    return Mat7x12(r_inv.asDiagonal() * (lin.B.transpose() * Sk));
  };

  // One RK4 step of the reversed-time Riccati flow from t_hi down to t_lo. Where the grid step is
  // too coarse for the local dynamics (RK4 instability shows as S changing by more than half its
  // size in one step),
  // the interval is split into four, recursively (at most 3 levels: 64 substeps).
  const double q_norm = Q.norm();
  std::function<bool(Mat12&, double, double, const CascadeLinearization&,
                     const CascadeLinearization&, int)>
      step = [&](Mat12& Sk, double t_hi, double t_lo, const CascadeLinearization& lin_hi,
                 const CascadeLinearization& lin_lo, int depth) -> bool {
    const double dt = t_hi - t_lo;
    const CascadeLinearization lin_mid = linearize(0.5 * (t_hi + t_lo));
    const Mat12 k1 = rhs(Sk, lin_hi);
    const Mat12 k2 = rhs(Sk + 0.5 * dt * k1, lin_mid);
    const Mat12 k3 = rhs(Sk + 0.5 * dt * k2, lin_mid);
    const Mat12 k4 = rhs(Sk + dt * k3, lin_lo);
    Mat12 next = Sk + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    const bool ok =
        next.allFinite() && (next - Sk).norm() <= 0.5 * Sk.norm() + 2.0 * dt * q_norm;
    if (!ok && depth < 3) {
      ++c.riccati_splits_;
      Mat12 sub = Sk;
      CascadeLinearization hi = lin_hi;
      for (int i = 0; i < 4; ++i) {
        const double a = t_hi - (i + 1) * dt / 4.0;
        const CascadeLinearization lo = i == 3 ? lin_lo : linearize(a);
        if (!step(sub, t_hi - i * dt / 4.0, a, hi, lo, depth + 1)) return false;
        hi = lo;
      }
      Sk = sub;
      return true;
    }
    if (!next.allFinite()) return false;
    Sk = 0.5 * (next + next.transpose());
    return true;
  };

  CascadeLinearization lin_hi = linearize(c.times_[n]);
  c.costs_[n] = S;
  c.gains_[n] = gain(S, lin_hi);
  for (int k = n - 1; k >= 0; --k) {
    const CascadeLinearization lin_lo = linearize(c.times_[k]);
    if (!step(S, c.times_[k + 1], c.times_[k], lin_hi, lin_lo, 0)) {
      throw std::runtime_error("TvlqrController::Synthesize: Riccati integration diverged at t = " +
                               std::to_string(c.times_[k]) +
                               " s even with 64 substeps; the trajectory is too aggressive for "
                               "the model (or try a smaller step)");
    }
    c.costs_[k] = S;
    c.gains_[k] = gain(S, lin_lo);
    lin_hi = lin_lo;
  }
  return c;
}

Eigen::Matrix<double, 7, 12> TvlqrController::GainAt(double t) const {
  if (t >= duration_) {
    return t > duration_ ? Mat7x12(final_lqr_.K) : gains_.back();
  }
  if (t <= 0.0) return gains_.front();
  const double h = times_[1] - times_[0];
  const int k = std::min(static_cast<int>(t / h), static_cast<int>(times_.size()) - 2);
  const double a = std::clamp((t - times_[k]) / h, 0.0, 1.0);
  return (1.0 - a) * gains_[k] + a * gains_[k + 1];
}

Eigen::Matrix<double, 12, 12> TvlqrController::CostToGoAt(double t) const {
  if (t >= duration_) return t > duration_ ? Mat12(final_lqr_.S) : costs_.back();
  if (t <= 0.0) return costs_.front();
  const double h = times_[1] - times_[0];
  const int k = std::min(static_cast<int>(t / h), static_cast<int>(times_.size()) - 2);
  const double a = std::clamp((t - times_[k]) / h, 0.0, 1.0);
  return (1.0 - a) * costs_[k] + a * costs_[k + 1];
}

AttitudeCommand TvlqrController::Command(double t, const StateVector& x_estimate) const {
  const TvlqrNominal n = NominalAt(t);
  const InputVector u = n.u.ToVector() - GainAt(t) * StateError(x_estimate, n.x);
  return AttitudeCommand::FromVector(u);
}

}  // namespace clutterfly::control
