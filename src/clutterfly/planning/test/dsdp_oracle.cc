#include "dsdp_oracle.h"

#include <vector>

extern "C" {
#include <dsdp/dsdp5.h>
}

namespace clutterfly::planning::testing {

bool SolveWithDsdp(const optimization::ReducedSdp& reduced, Eigen::VectorXd* x, double* objective) {
  // Ours: minimize c'x s.t. F0 + sum x_i F_i psd.  DSDP: maximize b'y s.t. C - sum y_i A_i psd.
  // So b = -c, C = F0, A_i = -F_i. The LP block goes in as 1x1 SDP blocks.
  const int m = reduced.num_variables;
  const int num_psd = static_cast<int>(reduced.block_sizes.size()) - (reduced.has_lp_block ? 1 : 0);
  const int lp_size = reduced.has_lp_block ? reduced.block_sizes.back() : 0;
  const int nblocks = num_psd + lp_size;
  auto cone_block = [&](const optimization::ReducedSdp::Entry& e) {
    return e.block < num_psd ? e.block : num_psd + e.row;
  };
  auto cone_size = [&](int b) { return b < num_psd ? reduced.block_sizes[b] : 1; };
  auto packed = [&](const optimization::ReducedSdp::Entry& e) {
    if (e.block >= num_psd) return 0;
    // Lower-triangular row-packed index of (i, j), i >= j.
    const int i = e.col, j = e.row;
    return i * (i + 1) / 2 + j;
  };
  // DSDP keeps pointers to the data: everything lives until DSDPDestroy.
  std::vector<std::vector<std::vector<int>>> ind(static_cast<size_t>(m) + 1,
                                                 std::vector<std::vector<int>>(nblocks));
  std::vector<std::vector<std::vector<double>>> val(static_cast<size_t>(m) + 1,
                                                    std::vector<std::vector<double>>(nblocks));
  for (const auto& e : reduced.constant) {
    ind[0][cone_block(e)].push_back(packed(e));
    val[0][cone_block(e)].push_back(e.value);
  }
  for (int i = 0; i < m; ++i) {
    for (const auto& e : reduced.coefficients[i]) {
      ind[i + 1][cone_block(e)].push_back(packed(e));
      val[i + 1][cone_block(e)].push_back(-e.value);
    }
  }
  DSDP dsdp;
  if (DSDPCreate(m, &dsdp) != 0) return false;
  SDPCone cone;
  DSDPCreateSDPCone(dsdp, nblocks, &cone);
  for (int b = 0; b < nblocks; ++b) {
    SDPConeSetBlockSize(cone, b, cone_size(b));
    for (int i = 0; i <= m; ++i) {
      if (ind[i][b].empty()) continue;
      SDPConeSetASparseVecMat(cone, b, i, cone_size(b), 1.0, 0, ind[i][b].data(),
                              val[i][b].data(), static_cast<int>(ind[i][b].size()));
    }
  }
  for (int i = 0; i < m; ++i) DSDPSetDualObjective(dsdp, i + 1, -reduced.objective(i));
  DSDPSetGapTolerance(dsdp, 1e-9);
  DSDPSetMaxIts(dsdp, 500);
  DSDPSetYBounds(dsdp, -1e7, 1e7);
  bool ok = DSDPSetup(dsdp) == 0 && DSDPSolve(dsdp) == 0;
  DSDPTerminationReason reason;
  DSDPStopReason(dsdp, &reason);
  DSDPSolutionType type;
  DSDPGetSolutionType(dsdp, &type);
  ok = ok && reason == DSDP_CONVERGED && type == DSDP_PDFEASIBLE;
  std::vector<double> y(static_cast<size_t>(m));
  DSDPGetY(dsdp, y.data(), m);
  double dobj = 0.0;
  DSDPGetDObjective(dsdp, &dobj);
  DSDPDestroy(dsdp);
  x->resize(m);
  for (int i = 0; i < m; ++i) (*x)(i) = y[i];
  *objective = reduced.objective.dot(*x) + reduced.objective_constant;
  return ok;
}

}  // namespace clutterfly::planning::testing
