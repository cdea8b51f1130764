#include "clutterfly/optimization/sdp_csdp.h"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <new>
#include <string>

extern "C" {
#include <declarations.h>
}

namespace clutterfly::optimization {

namespace {

/** CSDP's op_o keeps a static pointer to its work arrays: never run two solves at once. */
std::mutex& CsdpMutex() {
  static std::mutex mutex;
  return mutex;
}

template <typename T>
T* CAlloc(size_t count) {
  void* p = std::calloc(count == 0 ? 1 : count, sizeof(T));
  if (p == nullptr) throw std::bad_alloc();
  return static_cast<T*>(p);
}

/** Owns every allocation handed to CSDP and frees it with CSDP's own routines. */
struct CsdpData {
  int n{0};
  int k{0};
  blockmatrix C{0, nullptr};
  double* a{nullptr};
  constraintmatrix* constraints{nullptr};
  blockmatrix X{0, nullptr};
  blockmatrix Z{0, nullptr};
  double* y{nullptr};
  bool have_solution{false};  // X, y, Z allocated by initsoln

  blockmatrix work1{0, nullptr}, work2{0, nullptr}, work3{0, nullptr};
  blockmatrix bestx{0, nullptr}, bestz{0, nullptr}, cholxinv{0, nullptr}, cholzinv{0, nullptr};
  blockmatrix Zi{0, nullptr}, dZ{0, nullptr}, dX{0, nullptr};
  bool have_work{false};
  bool have_packed{false};
  bool have_steps{false};
  double* vec[8]{};
  double* diagO{nullptr};
  double* rhs{nullptr};
  double* dy{nullptr};
  double* dy1{nullptr};
  double* Fp{nullptr};
  double* besty{nullptr};
  double* O{nullptr};
  sparseblock** byblocks{nullptr};
  constraintmatrix fill{nullptr};
  bool have_fill{false};

  ~CsdpData() {
    if (have_fill) {
      sparseblock* p = fill.blocks;
      while (p != nullptr) {
        sparseblock* next = p->next;
        std::free(p->entries);
        std::free(p->iindices);
        std::free(p->jindices);
        std::free(p);
        p = next;
      }
    }
    std::free(byblocks);
    std::free(O);
    std::free(besty);
    std::free(Fp);
    std::free(dy1);
    std::free(dy);
    std::free(rhs);
    std::free(diagO);
    for (double* v : vec) std::free(v);
    if (have_steps) {
      free_mat(Zi);
      free_mat(dZ);
      free_mat(dX);
    }
    if (have_packed) {
      free_mat_packed(bestx);
      free_mat_packed(bestz);
      free_mat_packed(cholxinv);
      free_mat_packed(cholzinv);
    }
    if (have_work) {
      free_mat(work1);
      free_mat(work2);
      free_mat(work3);
    }
    if (have_solution) {
      // free_prob releases C, a, the constraints, X, y and Z.
      free_prob(n, k, C, a, constraints, X, y, Z);
      return;
    }
    if (constraints != nullptr) {
      for (int i = 1; i <= k; ++i) {
        sparseblock* p = constraints[i].blocks;
        while (p != nullptr) {
          sparseblock* next = p->next;
          std::free(p->entries);
          std::free(p->iindices);
          std::free(p->jindices);
          std::free(p);
          p = next;
        }
      }
      std::free(constraints);
    }
    std::free(a);
    if (C.blocks != nullptr) {
      for (int b = 1; b <= C.nblocks; ++b) std::free(C.blocks[b].data.vec);
      std::free(C.blocks);
    }
  }
};

SdpStatus StatusFromCsdp(int code) {
  switch (code) {
    case 0: return SdpStatus::kOptimal;
    case 1: return SdpStatus::kUnbounded;   // CSDP's primal (our dual) infeasible
    case 2: return SdpStatus::kInfeasible;  // CSDP's dual (our problem) infeasible
    case 3: return SdpStatus::kReducedAccuracy;
    case 4: return SdpStatus::kIterationLimit;
    default: return SdpStatus::kNumericalError;
  }
}

std::string CsdpCodeMessage(int code) {
  switch (code) {
    case 0: return "solved";
    case 1: return "CSDP: primal infeasible (our problem unbounded or infeasible)";
    case 2: return "CSDP: dual infeasible (our problem infeasible)";
    case 3: return "CSDP: solved with reduced accuracy";
    case 4: return "CSDP: maximum iterations reached";
    case 5: return "CSDP: stuck at edge of primal feasibility";
    case 6: return "CSDP: stuck at edge of dual feasibility";
    case 7: return "CSDP: lack of progress";
    case 8: return "CSDP: X, Z or O was singular";
    case 9: return "CSDP: NaN or Inf values";
    default: return "CSDP: return code " + std::to_string(code);
  }
}

}  // namespace

void SolveReducedWithCsdp(const ReducedSdp& reduced, const SdpOptions& options, Eigen::VectorXd* x,
                          SdpSolution* solution) {
  CsdpData d;
  const int k = reduced.num_variables;
  const int nb = static_cast<int>(reduced.block_sizes.size());
  int n = 0;
  for (int s : reduced.block_sizes) n += s;
  d.n = n;
  d.k = k;
  const int lp_block = reduced.has_lp_block ? nb - 1 : -1;

  // C = -F0 (CSDP's dual slack is Z = sum_i y_i A_i - C).
  d.C.nblocks = nb;
  d.C.blocks = CAlloc<blockrec>(static_cast<size_t>(nb) + 1);
  for (int b = 0; b < nb; ++b) {
    blockrec& r = d.C.blocks[b + 1];
    r.blocksize = reduced.block_sizes[b];
    if (b == lp_block) {
      r.blockcategory = DIAG;
      r.data.vec = CAlloc<double>(static_cast<size_t>(r.blocksize) + 1);
    } else {
      r.blockcategory = MATRIX;
      r.data.mat = CAlloc<double>(static_cast<size_t>(r.blocksize) * r.blocksize);
    }
  }
  for (const ReducedSdp::Entry& e : reduced.constant) {
    blockrec& r = d.C.blocks[e.block + 1];
    if (r.blockcategory == DIAG) {
      r.data.vec[e.row + 1] = -e.value;
    } else {
      const int s = r.blocksize;
      r.data.mat[static_cast<size_t>(e.col) * s + e.row] = -e.value;
      r.data.mat[static_cast<size_t>(e.row) * s + e.col] = -e.value;
    }
  }
  d.a = CAlloc<double>(static_cast<size_t>(k) + 1);
  for (int i = 0; i < k; ++i) d.a[i + 1] = reduced.objective(i);

  // Constraint matrices A_i = F_i, one sparse block per (variable, block).
  d.constraints = CAlloc<constraintmatrix>(static_cast<size_t>(k) + 1);
  std::vector<sparseblock*> last_by_block(static_cast<size_t>(nb) + 1, nullptr);
  d.byblocks = CAlloc<sparseblock*>(static_cast<size_t>(nb) + 1);
  for (int i = 0; i < k; ++i) {
    const auto& list = reduced.coefficients[i];
    sparseblock* tail = nullptr;
    for (size_t s = 0; s < list.size();) {
      size_t t = s;
      while (t < list.size() && list[t].block == list[s].block) ++t;
      const int count = static_cast<int>(t - s);
      auto* p = CAlloc<sparseblock>(1);
      p->entries = CAlloc<double>(static_cast<size_t>(count) + 1);
      p->iindices = CAlloc<int>(static_cast<size_t>(count) + 1);
      p->jindices = CAlloc<int>(static_cast<size_t>(count) + 1);
      p->numentries = count;
      p->blocknum = list[s].block + 1;
      p->blocksize = reduced.block_sizes[list[s].block];
      p->constraintnum = i + 1;
      for (int q = 0; q < count; ++q) {
        const ReducedSdp::Entry& e = list[s + q];
        p->entries[q + 1] = e.value;
        p->iindices[q + 1] = e.row + 1;
        p->jindices[q + 1] = e.col + 1;
      }
      // Dense handling in CSDP's O computation pays when the block is big relative to its
      // entries; the same trade-off as CSDP's easy_sdp, written here for our data.
      const bool is_diag = list[s].block == lp_block;
      const double bs = p->blocksize;
      p->issparse = (is_diag || count <= 5 ||
                     static_cast<double>(k) * count * count <= 0.125 * bs * bs * bs)
                        ? 1
                        : 0;
      if (tail == nullptr) {
        d.constraints[i + 1].blocks = p;
      } else {
        tail->next = p;
      }
      tail = p;
      // Chain blocks with the same number in increasing constraint order.
      sparseblock*& last = last_by_block[p->blocknum];
      if (last == nullptr) {
        d.byblocks[p->blocknum] = p;
      } else {
        last->nextbyblock = p;
      }
      last = p;
      s = t;
    }
  }

  alloc_mat(d.C, &d.work1);
  alloc_mat(d.C, &d.work2);
  alloc_mat(d.C, &d.work3);
  d.have_work = true;
  alloc_mat_packed(d.C, &d.bestx);
  alloc_mat_packed(d.C, &d.bestz);
  alloc_mat_packed(d.C, &d.cholxinv);
  alloc_mat_packed(d.C, &d.cholzinv);
  d.have_packed = true;
  alloc_mat(d.C, &d.Zi);
  alloc_mat(d.C, &d.dZ);
  alloc_mat(d.C, &d.dX);
  d.have_steps = true;
  const size_t nk = static_cast<size_t>(std::max(n, k)) + 1;
  for (double*& v : d.vec) v = CAlloc<double>(nk);
  d.diagO = CAlloc<double>(nk);
  d.rhs = CAlloc<double>(static_cast<size_t>(k) + 1);
  d.dy = CAlloc<double>(static_cast<size_t>(k) + 1);
  d.dy1 = CAlloc<double>(static_cast<size_t>(k) + 1);
  d.Fp = CAlloc<double>(static_cast<size_t>(k) + 1);
  d.besty = CAlloc<double>(static_cast<size_t>(k) + 1);
  const size_t ldam = (k % 2 == 0) ? static_cast<size_t>(k) + 1 : static_cast<size_t>(k);
  d.O = CAlloc<double>(ldam * ldam);

  makefill(k, d.C, d.constraints, &d.fill, d.work1, 0);
  d.have_fill = true;
  sort_entries(k, d.C, d.constraints);
  initsoln(n, k, d.C, d.a, d.constraints, &d.X, &d.y, &d.Z);
  d.have_solution = true;

  paramstruc params{};
  params.axtol = options.feasibility_tolerance;
  params.atytol = options.feasibility_tolerance;
  params.objtol = options.relative_gap;
  params.pinftol = 1.0e8;
  params.dinftol = 1.0e8;
  params.maxiter = options.max_iterations;
  params.minstepfrac = 0.90;
  params.maxstepfrac = 0.97;
  params.minstepp = 1.0e-8;
  params.minstepd = 1.0e-8;
  params.usexzgap = 1;
  params.tweakgap = 0;
  params.affine = 0;
  params.perturbobj = options.perturb_objective ? 1 : 0;
  params.fastmode = 0;

  double pobj = 0.0;
  double dobj = 0.0;
  int code = 0;
  {
    std::lock_guard<std::mutex> lock(CsdpMutex());
    code = sdp(n, k, d.C, d.a, reduced.objective_constant, d.constraints, d.byblocks, d.fill, d.X,
               d.y, d.Z, d.cholxinv, d.cholzinv, &pobj, &dobj, d.work1, d.work2, d.work3,
               d.vec[0], d.vec[1], d.vec[2], d.vec[3], d.vec[4], d.vec[5], d.vec[6], d.vec[7],
               d.diagO, d.bestx, d.besty, d.bestz, d.Zi, d.O, d.rhs, d.dZ, d.dX, d.dy, d.dy1,
               d.Fp, 0, params);
  }
  x->resize(k);
  for (int i = 0; i < k; ++i) (*x)(i) = d.y[i + 1];
  solution->csdp_return_code = code;
  solution->status = StatusFromCsdp(code);
  solution->message = CsdpCodeMessage(code);
  // CSDP: pobj = tr(C X) + offset (its primal, maximized: our lower bound), dobj = a'y + offset.
  solution->objective = dobj;
  solution->dual_bound = pobj;
}

}  // namespace clutterfly::optimization
