#include "clutterfly/trajectory/piecewise_polynomial.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "clutterfly/trajectory/bernstein.h"
#include "clutterfly/trajectory/polynomial_roots.h"

namespace clutterfly::trajectory {

PiecewisePolynomial::PiecewisePolynomial(std::vector<double> durations,
                                         std::vector<Eigen::MatrixXd> control_points)
    : durations_(std::move(durations)), pieces_(std::move(control_points)) {
  if (durations_.size() != pieces_.size()) {
    throw std::invalid_argument("PiecewisePolynomial: expected one duration per piece, got " +
                                std::to_string(durations_.size()) + " durations for " +
                                std::to_string(pieces_.size()) + " pieces");
  }
  for (size_t j = 0; j < pieces_.size(); ++j) {
    const std::string piece = "piece " + std::to_string(j);
    if (!(durations_[j] > 0.0) || !std::isfinite(durations_[j])) {
      throw std::invalid_argument("PiecewisePolynomial: " + piece +
                                  " has duration " + std::to_string(durations_[j]) +
                                  " s; expected a positive finite number");
    }
    if (pieces_[j].rows() < 1 || pieces_[j].cols() < 1) {
      throw std::invalid_argument("PiecewisePolynomial: " + piece + " has no coefficients");
    }
    if (pieces_[j].rows() != pieces_[0].rows() || pieces_[j].cols() != pieces_[0].cols()) {
      throw std::invalid_argument(
          "PiecewisePolynomial: " + piece + " is " + std::to_string(pieces_[j].rows()) + "x" +
          std::to_string(pieces_[j].cols()) + "; expected " + std::to_string(pieces_[0].rows()) +
          "x" + std::to_string(pieces_[0].cols()) + " like piece 0");
    }
    if (!pieces_[j].allFinite()) {
      throw std::invalid_argument("PiecewisePolynomial: " + piece + " has a non-finite value");
    }
  }
}

PiecewisePolynomial PiecewisePolynomial::FromMonomial(
    std::vector<double> durations, const std::vector<Eigen::MatrixXd>& coefficients) {
  std::vector<Eigen::MatrixXd> pieces;
  pieces.reserve(coefficients.size());
  for (size_t j = 0; j < coefficients.size(); ++j) {
    const Eigen::MatrixXd& a = coefficients[j];
    const int d = static_cast<int>(a.rows()) - 1;
    if (d < 0 || j >= durations.size()) {
      pieces.push_back(a);  // the constructor reports the problem
      continue;
    }
    // Coefficients in s: a_k T^k.
    Eigen::MatrixXd in_s = a;
    double Tk = 1.0;
    for (int k = 0; k <= d; ++k) {
      in_s.row(k) *= Tk;
      Tk *= durations[j];
    }
    pieces.push_back(MonomialToBernstein(d) * in_s);
  }
  return PiecewisePolynomial(std::move(durations), std::move(pieces));
}

double PiecewisePolynomial::total_duration() const {
  return std::accumulate(durations_.begin(), durations_.end(), 0.0);
}

double PiecewisePolynomial::start_time(int piece) const {
  double t = 0;
  for (int j = 0; j < piece; ++j) t += durations_.at(j);
  return t;
}

int PiecewisePolynomial::PieceAt(double t) const {
  if (pieces_.empty()) throw std::logic_error("PiecewisePolynomial::PieceAt: empty trajectory");
  double start = 0;
  for (int j = 0; j < num_pieces(); ++j) {
    if (t < start + durations_[j]) return j;
    start += durations_[j];
  }
  return num_pieces() - 1;
}

Eigen::VectorXd PiecewisePolynomial::EvaluatePiece(int piece, double s, int order) const {
  const Eigen::MatrixXd& P = pieces_.at(piece);
  if (order < 0) throw std::invalid_argument("EvaluatePiece: negative derivative order");
  if (order == 0) return EvaluateBernstein(P, s);
  Eigen::VectorXd v = EvaluateBernstein(BernsteinDerivative(P, order), s);
  return v / std::pow(durations_[piece], order);
}

Eigen::VectorXd PiecewisePolynomial::Evaluate(double t, int order) const {
  if (pieces_.empty()) throw std::logic_error("PiecewisePolynomial::Evaluate: empty trajectory");
  const int j = PieceAt(t);
  const double s = std::clamp((t - start_time(j)) / durations_[j], 0.0, 1.0);
  return EvaluatePiece(j, s, order);
}

Eigen::Vector3d PiecewisePolynomial::Position(double t, int order) const {
  const Eigen::VectorXd v = Evaluate(t, order);
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int i = 0; i < std::min<int>(3, static_cast<int>(v.size())); ++i) p[i] = v[i];
  return p;
}

double PiecewisePolynomial::Yaw(double t, int order) const {
  if (dim() < 4) return 0.0;
  return Evaluate(t, order)[3];
}

Eigen::MatrixXd PiecewisePolynomial::MonomialCoefficients(int piece) const {
  const Eigen::MatrixXd& P = pieces_.at(piece);
  const int d = static_cast<int>(P.rows()) - 1;
  Eigen::MatrixXd a = BernsteinToMonomial(d) * P;  // in s
  const double T = durations_[piece];
  double Tk = 1.0;
  for (int k = 0; k <= d; ++k) {
    a.row(k) /= Tk;
    Tk *= T;
  }
  return a;
}

double PiecewisePolynomial::ContinuityError(int order) const {
  double worst = 0.0;
  for (int j = 0; j + 1 < num_pieces(); ++j) {
    for (int o = 0; o <= order; ++o) {
      const Eigen::VectorXd left = EvaluatePiece(j, 1.0, o);
      const Eigen::VectorXd right = EvaluatePiece(j + 1, 0.0, o);
      worst = std::max(worst, (left - right).cwiseAbs().maxCoeff());
    }
  }
  return worst;
}

PiecewisePolynomial PiecewisePolynomial::ScaledToDuration(double total) const {
  if (!(total > 0.0) || !std::isfinite(total)) {
    throw std::invalid_argument("ScaledToDuration: expected a positive duration, got " +
                                std::to_string(total));
  }
  const double factor = total / total_duration();
  std::vector<double> d = durations_;
  for (double& x : d) x *= factor;
  return PiecewisePolynomial(std::move(d), pieces_);
}

double PiecewisePolynomial::PeakSpeed() const {
  double best = 0.0;
  const int nout = std::min(3, dim());
  for (int j = 0; j < num_pieces(); ++j) {
    // Velocity in s: degree d-1; squared speed in s has degree 2d-2. Work in monomials of s.
    const Eigen::MatrixXd V = BernsteinDerivative(pieces_[j], 1);
    const int dv = static_cast<int>(V.rows()) - 1;
    const Eigen::MatrixXd Vm = BernsteinToMonomial(dv) * V;
    Eigen::VectorXd sq = Eigen::VectorXd::Zero(2 * dv + 1);
    for (int c = 0; c < nout; ++c) {
      for (int a = 0; a <= dv; ++a) {
        for (int b = 0; b <= dv; ++b) sq[a + b] += Vm(a, c) * Vm(b, c);
      }
    }
    Eigen::VectorXd dsq = Eigen::VectorXd::Zero(std::max(1, 2 * dv));
    for (int k = 1; k <= 2 * dv; ++k) dsq[k - 1] = k * sq[k];
    std::vector<double> candidates = RealRootsInInterval(dsq, 0.0, 1.0);
    candidates.push_back(0.0);
    candidates.push_back(1.0);
    for (double s : candidates) {
      double v = 0;
      for (int k = 2 * dv; k >= 0; --k) v = v * s + sq[k];
      best = std::max(best, std::sqrt(std::max(0.0, v)) / durations_[j]);
    }
  }
  return best;
}

PiecewisePolynomial PiecewisePolynomial::ScaledToPeakSpeed(double speed) const {
  if (!(speed > 0.0) || !std::isfinite(speed)) {
    throw std::invalid_argument("ScaledToPeakSpeed: expected a positive speed in m/s, got " +
                                std::to_string(speed));
  }
  const double peak = PeakSpeed();
  if (!(peak > 0.0)) {
    throw std::invalid_argument("ScaledToPeakSpeed: the trajectory never moves");
  }
  return ScaledToDuration(total_duration() * peak / speed);
}

PiecewisePolynomial PiecewisePolynomial::Elevated(int new_degree) const {
  const int d = degree();
  if (new_degree < d) {
    throw std::invalid_argument("Elevated: new degree " + std::to_string(new_degree) +
                                " is below the current degree " + std::to_string(d));
  }
  std::vector<Eigen::MatrixXd> pieces;
  pieces.reserve(pieces_.size());
  for (const auto& P : pieces_) pieces.push_back(ElevateBernstein(P, new_degree));
  return PiecewisePolynomial(durations_, std::move(pieces));
}

PiecewisePolynomial PiecewisePolynomial::WithYaw() const {
  if (dim() >= 4) return *this;
  std::vector<Eigen::MatrixXd> pieces;
  for (const auto& P : pieces_) {
    Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(P.rows(), 4);
    Q.leftCols(P.cols()) = P;
    pieces.push_back(std::move(Q));
  }
  return PiecewisePolynomial(durations_, std::move(pieces));
}

}  // namespace clutterfly::trajectory
