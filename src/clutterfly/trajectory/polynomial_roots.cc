#include "clutterfly/trajectory/polynomial_roots.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>

namespace clutterfly::trajectory {

int EffectiveDegree(const Eigen::VectorXd& c, double relative_tolerance) {
  if (c.size() == 0) throw std::invalid_argument("EffectiveDegree: empty coefficient vector");
  const double scale = c.cwiseAbs().maxCoeff();
  if (!(scale > 0.0)) return 0;
  int n = static_cast<int>(c.size()) - 1;
  while (n > 0 && std::abs(c[n]) <= relative_tolerance * scale) --n;
  return n;
}

Eigen::VectorXcd CompanionRoots(const Eigen::VectorXd& c, int degree) {
  const int n = degree;
  if (n < 1 || n >= c.size() || c[n] == 0.0) {
    throw std::invalid_argument("CompanionRoots: degree " + std::to_string(n) +
                                " with " + std::to_string(c.size()) +
                                " coefficients; expected 1 <= degree < size and a nonzero "
                                "leading coefficient");
  }
  Eigen::VectorXcd z(n);
  if (n == 1) {
    z[0] = -c[0] / c[1];
    return z;
  }
  Eigen::MatrixXd companion = Eigen::MatrixXd::Zero(n, n);
  for (int i = 1; i < n; ++i) companion(i, i - 1) = 1.0;
  for (int i = 0; i < n; ++i) companion(i, n - 1) = -c[i] / c[n];
  return Eigen::EigenSolver<Eigen::MatrixXd>(companion, false).eigenvalues();
}

double PolishRoot(const Eigen::VectorXd& c, int degree, double x, int max_steps, double max_step) {
  if (degree < 0 || degree >= c.size()) {
    throw std::invalid_argument("PolishRoot: degree " + std::to_string(degree) + " with " +
                                std::to_string(c.size()) + " coefficients; expected 0 <= degree < size");
  }
  for (int it = 0; it < max_steps; ++it) {
    double p = 0.0, dp = 0.0;
    for (int k = degree; k >= 0; --k) {  // Horner for p and p'
      dp = dp * x + p;
      p = p * x + c[k];
    }
    if (dp == 0.0) break;
    const double step = p / dp;
    if (!std::isfinite(step) || std::abs(step) > max_step) break;
    x -= step;
  }
  return x;
}

std::vector<double> RealRootsInInterval(const Eigen::VectorXd& c, double lo, double hi) {
  std::vector<double> roots;
  if (c.size() == 0) return roots;
  const int n = EffectiveDegree(c, 1e-13);
  if (n == 0) return roots;  // constant or identically zero: no isolated roots
  const Eigen::VectorXcd z = CompanionRoots(c, n);
  const double width = std::max(1.0, hi - lo);
  for (int i = 0; i < z.size(); ++i) {
    if (std::abs(z[i].imag()) > 1e-7 * std::max(1.0, std::abs(z[i]))) continue;
    const double x = PolishRoot(c, n, z[i].real(), 3, 1e-3 * width);
    if (x >= lo - 1e-12 && x <= hi + 1e-12) roots.push_back(std::clamp(x, lo, hi));
  }
  std::sort(roots.begin(), roots.end());
  return roots;
}

}  // namespace clutterfly::trajectory
