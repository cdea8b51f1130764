#include "test/dsdp_mvie.h"

#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>

extern "C" {
#include <dsdp5.h>
}

namespace clutterfly::regions::testing {
namespace {

// DSDP variables (1-based): C entries, d, diag(Z), off-diagonal Z, the tower s1, s2 and t.
enum Var : int {
  kC00 = 1, kC11, kC22, kC01, kC02, kC12,
  kD0, kD1, kD2,
  kZ00, kZ11, kZ22, kZ10, kZ20, kZ21,
  kS1, kS2, kT,
  kNumVars = kT
};

// Packed lower-triangular index of entry (i, j), i >= j, as DSDP stores symmetric blocks.
int Packed(int i, int j) { return i >= j ? i * (i + 1) / 2 + j : j * (j + 1) / 2 + i; }

// The blocks of S(y) = C - sum_i A_i y_i >= 0, built as S's coefficients (A_i = -coefficient).
class Blocks {
 public:
  int Add(int size) {
    sizes_.push_back(size);
    return static_cast<int>(sizes_.size()) - 1;
  }
  // S(block)(i, j) gets `value` * y_var (var = 0: the constant).
  void Set(int block, int var, int i, int j, double value) {
    auto& entries = data_[{block, var}];
    entries[Packed(i, j)] += value;
  }
  int num_blocks() const { return static_cast<int>(sizes_.size()); }
  int size(int block) const { return sizes_[block]; }
  const std::map<std::pair<int, int>, std::map<int, double>>& data() const { return data_; }

 private:
  std::vector<int> sizes_;
  std::map<std::pair<int, int>, std::map<int, double>> data_;
};

}  // namespace

DsdpMvieResult SolveMvieWithDsdp(const Eigen::MatrixX3d& A_in, const Eigen::VectorXd& b_in,
                                 double gap_tolerance) {
  DsdpMvieResult result;
  const int m = static_cast<int>(A_in.rows());
  Blocks blocks;
  const int main_block = blocks.Add(6);
  const int cone = main_block;
  // [[C, Z], [Z^T, diag(Z)]].
  blocks.Set(cone, kC00, 0, 0, 1);
  blocks.Set(cone, kC11, 1, 1, 1);
  blocks.Set(cone, kC22, 2, 2, 1);
  blocks.Set(cone, kC01, 1, 0, 1);
  blocks.Set(cone, kC02, 2, 0, 1);
  blocks.Set(cone, kC12, 2, 1, 1);
  // Z(r, c) at S(r, 3 + c), Z lower triangular.
  blocks.Set(cone, kZ00, 3, 0, 1);
  blocks.Set(cone, kZ11, 4, 1, 1);
  blocks.Set(cone, kZ22, 5, 2, 1);
  blocks.Set(cone, kZ10, 3, 1, 1);
  blocks.Set(cone, kZ20, 3, 2, 1);
  blocks.Set(cone, kZ21, 4, 2, 1);
  blocks.Set(cone, kZ00, 3, 3, 1);
  blocks.Set(cone, kZ11, 4, 4, 1);
  blocks.Set(cone, kZ22, 5, 5, 1);
  // The geometric-mean tower.
  const int t1 = blocks.Add(2);
  blocks.Set(t1, kZ00, 0, 0, 1);
  blocks.Set(t1, kS1, 1, 0, 1);
  blocks.Set(t1, kZ11, 1, 1, 1);
  const int t2 = blocks.Add(2);
  blocks.Set(t2, kZ22, 0, 0, 1);
  blocks.Set(t2, kS2, 1, 0, 1);
  blocks.Set(t2, kT, 1, 1, 1);
  const int t3 = blocks.Add(2);
  blocks.Set(t3, kS1, 0, 0, 1);
  blocks.Set(t3, kT, 1, 0, 1);
  blocks.Set(t3, kS2, 1, 1, 1);
  // Faces: [[(b - a.d) I, C a], [(C a)^T, b - a.d]].
  for (int i = 0; i < m; ++i) {
    const double n = A_in.row(i).norm();
    const Eigen::Vector3d a = A_in.row(i).transpose() / n;
    const double b = b_in(i) / n;
    const int f = blocks.Add(4);
    for (int k = 0; k < 4; ++k) {
      blocks.Set(f, 0, k, k, b);
      blocks.Set(f, kD0, k, k, -a(0));
      blocks.Set(f, kD1, k, k, -a(1));
      blocks.Set(f, kD2, k, k, -a(2));
    }
    // (C a)_r at S(3, r).
    blocks.Set(f, kC00, 3, 0, a(0));
    blocks.Set(f, kC11, 3, 1, a(1));
    blocks.Set(f, kC22, 3, 2, a(2));
    blocks.Set(f, kC01, 3, 0, a(1));
    blocks.Set(f, kC01, 3, 1, a(0));
    blocks.Set(f, kC02, 3, 0, a(2));
    blocks.Set(f, kC02, 3, 2, a(0));
    blocks.Set(f, kC12, 3, 1, a(2));
    blocks.Set(f, kC12, 3, 2, a(1));
  }

  DSDP dsdp;
  if (DSDPCreate(kNumVars, &dsdp) != 0) {
    result.message = "DSDPCreate failed";
    return result;
  }
  SDPCone sdpcone;
  DSDPCreateSDPCone(dsdp, blocks.num_blocks(), &sdpcone);
  for (int k = 0; k < blocks.num_blocks(); ++k) SDPConeSetBlockSize(sdpcone, k, blocks.size(k));
  // DSDP keeps pointers to the data: hold it until DSDPDestroy().
  std::vector<std::vector<int>> indices;
  std::vector<std::vector<double>> values;
  indices.reserve(blocks.data().size());
  values.reserve(blocks.data().size());
  for (const auto& [key, entries] : blocks.data()) {
    const auto [block, var] = key;
    std::vector<int> ind;
    std::vector<double> val;
    for (const auto& [index, coefficient] : entries) {
      if (coefficient == 0.0) continue;
      ind.push_back(index);
      // S = C - sum A_i y_i: the constant is C itself, a variable's coefficient is -A_i.
      val.push_back(var == 0 ? coefficient : -coefficient);
    }
    if (ind.empty()) continue;
    indices.push_back(std::move(ind));
    values.push_back(std::move(val));
    SDPConeSetASparseVecMat(sdpcone, block, var, blocks.size(block), 1.0, 0,
                            indices.back().data(), values.back().data(),
                            static_cast<int>(indices.back().size()));
  }
  DSDPSetDualObjective(dsdp, kT, 1.0);
  DSDPSetGapTolerance(dsdp, gap_tolerance);
  DSDPSetMaxIts(dsdp, 1000);
  int info = DSDPSetup(dsdp);
  if (info == 0) info = DSDPSolve(dsdp);
  DSDPTerminationReason reason = CONTINUE_ITERATING;
  DSDPSolutionType type = DSDP_PDUNKNOWN;
  DSDPStopReason(dsdp, &reason);
  DSDPGetSolutionType(dsdp, &type);
  std::vector<double> y(kNumVars);
  DSDPGetY(dsdp, y.data(), kNumVars);
  DSDPDestroy(dsdp);

  auto Y = [&](int var) { return y[var - 1]; };
  result.C << Y(kC00), Y(kC01), Y(kC02), Y(kC01), Y(kC11), Y(kC12), Y(kC02), Y(kC12), Y(kC22);
  result.d << Y(kD0), Y(kD1), Y(kD2);
  result.geometric_mean = Y(kT);
  const Eigen::LLT<Eigen::Matrix3d> llt(result.C);
  result.log_det = llt.info() == Eigen::Success
                       ? 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum()
                       : -INFINITY;
  result.ok = info == 0 && reason == DSDP_CONVERGED && type == DSDP_PDFEASIBLE;
  result.message = "DSDP info " + std::to_string(info) + ", stop reason " +
                   std::to_string(static_cast<int>(reason)) + ", solution type " +
                   std::to_string(static_cast<int>(type));
  return result;
}

}  // namespace clutterfly::regions::testing
