#include "clutterfly/planning/interval_sos.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/QR>

#include "clutterfly/trajectory/bernstein.h"

namespace clutterfly::planning {

namespace {

/** Sorts terms by variable and sums duplicates (drops exact zeros). */
optimization::AffineExpr Merged(optimization::AffineExpr e) {
  std::sort(e.terms.begin(), e.terms.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::pair<int, double>> out;
  out.reserve(e.terms.size());
  for (const auto& t : e.terms) {
    if (!out.empty() && out.back().first == t.first) {
      out.back().second += t.second;
    } else {
      out.push_back(t);
    }
  }
  out.erase(std::remove_if(out.begin(), out.end(), [](const auto& t) { return t.second == 0.0; }),
            out.end());
  e.terms = std::move(out);
  return e;
}

}  // namespace

IntervalSosBasis::IntervalSosBasis(int degree) : degree_(degree) {
  if (degree < 0 || degree > 20) {
    throw std::invalid_argument("IntervalSosBasis: degree must be in [0, 20], got " +
                                std::to_string(degree));
  }
  const int d = degree;
  int half1 = 0;  // degree of the basis of sigma1
  int half2 = -1;  // degree of the basis of sigma2 (-1: absent)
  if (d % 2 == 1) {
    half1 = half2 = (d - 1) / 2;
  } else {
    half1 = d / 2;
    half2 = d / 2 - 1;
  }
  size1_ = half1 + 1;
  size2_ = half2 >= 0 ? half2 + 1 : 0;
  for (int blk = 0; blk < 2; ++blk) {
    const int size = blk == 0 ? size1_ : size2_;
    for (int c = 0; c < size; ++c) {
      for (int r = 0; r <= c; ++r) entries_.push_back({blk, r, c});
    }
  }
  const int ne = num_entries();
  coefficient_map_ = Eigen::MatrixXd::Zero(d + 1, ne);
  for (int e = 0; e < ne; ++e) {
    const GramEntry& g = entries_[e];
    const int h = g.block == 0 ? half1 : half2;
    const double mult = g.row == g.col ? 1.0 : 2.0;
    const int l = g.row + g.col;
    // B_{a,h} B_{b,h} = C(h,a) C(h,b) / C(2h, a+b) B_{a+b, 2h}.
    const double w = mult * trajectory::Binomial(h, g.row) * trajectory::Binomial(h, g.col) / trajectory::Binomial(2 * h, l);
    if (d % 2 == 1) {
      if (g.block == 0) {
        // s B_{l,2h} = (l+1)/(2h+1) B_{l+1,2h+1}
        coefficient_map_(l + 1, e) += w * (l + 1) / static_cast<double>(d);
      } else {
        // (1-s) B_{l,2h} = (2h+1-l)/(2h+1) B_{l,2h+1}
        coefficient_map_(l, e) += w * (d - l) / static_cast<double>(d);
      }
    } else {
      if (g.block == 0) {
        coefficient_map_(l, e) += w;
      } else {
        // s(1-s) B_{l,2h} = C(2h,l) / C(2h+2,l+1) B_{l+1,2h+2}
        coefficient_map_(l + 1, e) += w * trajectory::Binomial(2 * h, l) / trajectory::Binomial(2 * h + 2, l + 1);
      }
    }
  }
  // T has full row rank (every coefficient receives a diagonal Gram entry). QR of T' gives
  // an orthonormal basis of range(T') (first d+1 columns of Q) and of null(T) (the rest).
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(coefficient_map_.transpose());
  const Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(ne, ne);
  null_space_ = q.rightCols(ne - (d + 1));
  const Eigen::MatrixXd ttt = coefficient_map_ * coefficient_map_.transpose();
  particular_map_ = coefficient_map_.transpose() * ttt.llt().solve(Eigen::MatrixXd::Identity(d + 1, d + 1));
}

Eigen::VectorXd IntervalSosBasis::Coefficients(const Eigen::MatrixXd& gram1,
                                               const Eigen::MatrixXd& gram2) const {
  if (gram1.rows() != size1_ || gram1.cols() != size1_ || gram2.rows() != size2_ ||
      gram2.cols() != size2_) {
    throw std::invalid_argument(
        "IntervalSosBasis::Coefficients: expected Gram matrices of sizes " +
        std::to_string(size1_) + " and " + std::to_string(size2_) + ", got " +
        std::to_string(gram1.rows()) + "x" + std::to_string(gram1.cols()) + " and " +
        std::to_string(gram2.rows()) + "x" + std::to_string(gram2.cols()));
  }
  Eigen::VectorXd g(num_entries());
  for (int e = 0; e < num_entries(); ++e) {
    const GramEntry& ge = entries_[e];
    const Eigen::MatrixXd& m = ge.block == 0 ? gram1 : gram2;
    g(e) = 0.5 * (m(ge.row, ge.col) + m(ge.col, ge.row));
  }
  return coefficient_map_ * g;
}

IntervalSosHandle AddIntervalNonnegativity(optimization::SdpProblem* problem, const IntervalSosBasis& basis,
                                           const std::vector<optimization::AffineExpr>& bernstein) {
  if (static_cast<int>(bernstein.size()) != basis.degree() + 1) {
    throw std::invalid_argument("AddIntervalNonnegativity: expected " +
                                std::to_string(basis.degree() + 1) +
                                " Bernstein coefficients, got " + std::to_string(bernstein.size()));
  }
  IntervalSosHandle h;
  const int nf = basis.num_free_parameters();
  if (nf > 0) h.first_free_parameter = problem->AddVariables(nf);
  const int sizes[2] = {basis.sigma1_size(), basis.sigma2_size()};
  int blocks[2] = {-1, -1};
  for (int b = 0; b < 2; ++b) {
    if (sizes[b] >= 2) blocks[b] = problem->AddPsdBlock(sizes[b]);
  }
  h.sigma1_block = blocks[0];
  h.sigma2_block = blocks[1];
  const Eigen::MatrixXd& P = basis.particular_map();
  const Eigen::MatrixXd& K = basis.null_space();
  for (int e = 0; e < basis.num_entries(); ++e) {
    optimization::AffineExpr expr;
    for (int k = 0; k <= basis.degree(); ++k) {
      const double w = P(e, k);
      if (std::abs(w) < 1e-15) continue;
      optimization::AffineExpr term = bernstein[k];
      term *= w;
      expr += term;
    }
    for (int f = 0; f < nf; ++f) {
      if (std::abs(K(e, f)) > 1e-15) expr.Add(h.first_free_parameter + f, K(e, f));
    }
    expr = Merged(std::move(expr));
    const auto& ge = basis.entries()[e];
    if (sizes[ge.block] >= 2) {
      problem->AddToBlock(blocks[ge.block], ge.row, ge.col, expr);
    } else {
      const int index = problem->AddNonnegative(expr);
      if (ge.block == 0) {
        h.sigma1_inequality = index;
      } else {
        h.sigma2_inequality = index;
      }
    }
  }
  return h;
}

void GramMatrices(const optimization::SdpProblem& problem, const IntervalSosHandle& handle,
                  const optimization::SdpSolution& solution, Eigen::MatrixXd* gram1, Eigen::MatrixXd* gram2) {
  auto get = [&](int block, int inequality, Eigen::MatrixXd* out) {
    if (block >= 0) {
      *out = solution.block_values.at(block);
    } else if (inequality >= 0) {
      *out = Eigen::MatrixXd::Constant(1, 1, solution.inequality_values(inequality));
    } else {
      *out = Eigen::MatrixXd(0, 0);
    }
  };
  (void)problem;
  get(handle.sigma1_block, handle.sigma1_inequality, gram1);
  get(handle.sigma2_block, handle.sigma2_inequality, gram2);
}

SosMinimumResult SosMinimumOnUnitInterval(const Eigen::VectorXd& bernstein,
                                          const optimization::SdpOptions& options) {
  if (bernstein.size() == 0) {
    throw std::invalid_argument("SosMinimumOnUnitInterval: empty coefficient vector");
  }
  if (!bernstein.allFinite()) {
    throw std::invalid_argument("SosMinimumOnUnitInterval: coefficients are not finite");
  }
  const int d = static_cast<int>(bernstein.size()) - 1;
  IntervalSosBasis basis(d);
  optimization::SdpProblem problem;
  const int gamma = problem.AddVariables(1);
  problem.AddObjective(gamma, -1.0);
  std::vector<optimization::AffineExpr> coeffs(static_cast<size_t>(d) + 1);
  for (int k = 0; k <= d; ++k) coeffs[k] = optimization::AffineExpr(bernstein(k)).Add(gamma, -1.0);
  const IntervalSosHandle h = AddIntervalNonnegativity(&problem, basis, coeffs);
  const optimization::SdpSolution sol = problem.Solve(options);
  SosMinimumResult result;
  result.status = sol.status;
  if (sol.y.size() > 0) {
    result.value = sol.y(gamma);
    GramMatrices(problem, h, sol, &result.gram1, &result.gram2);
  }
  return result;
}

}  // namespace clutterfly::planning
