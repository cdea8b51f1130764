#include "clutterfly/regions/mvie.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>

#include "clutterfly/geometry/lp.h"

namespace clutterfly::regions {

const char* ToString(MvieStatus status) {
  switch (status) {
    case MvieStatus::kOptimal:
      return "optimal";
    case MvieStatus::kIterationLimit:
      return "iteration limit";
    case MvieStatus::kEmpty:
      return "empty";
    case MvieStatus::kUnbounded:
      return "unbounded";
    case MvieStatus::kNumericalFailure:
      return "numerical failure";
  }
  return "unknown";
}

namespace {

using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;

constexpr double kInf = std::numeric_limits<double>::infinity();

// The symmetric matrix C is stored as c = (C00, C11, C22, C01, C02, C12); the variable vector is
// x = (c, d). Basis matrix E_k of entry k: e_p e_p^T on the diagonal, e_p e_q^T + e_q e_p^T off it.
constexpr int kP[6] = {0, 1, 2, 0, 0, 1};
constexpr int kQ[6] = {0, 1, 2, 1, 2, 2};

Eigen::Matrix3d SymFromVec(const Vec9& x) {
  Eigen::Matrix3d C;
  C << x(0), x(3), x(4), x(3), x(1), x(5), x(4), x(5), x(2);
  return C;
}

// Cholesky factor (lower) of the 9 x 9 Newton matrix, written out: Eigen's general-size paths
// cost several times more at this size. False if the matrix is not positive definite.
bool Cholesky9(const Mat9& H, Mat9* L) {
  for (int j = 0; j < 9; ++j) {
    double d = H(j, j);
    for (int k = 0; k < j; ++k) d -= (*L)(j, k) * (*L)(j, k);
    if (!(d > 0.0)) return false;
    d = std::sqrt(d);
    (*L)(j, j) = d;
    const double inv = 1.0 / d;
    for (int i = j + 1; i < 9; ++i) {
      double v = H(i, j);
      for (int k = 0; k < j; ++k) v -= (*L)(i, k) * (*L)(j, k);
      (*L)(i, j) = v * inv;
    }
  }
  return true;
}

// Solves L L^T x = b.
Vec9 CholeskySolve9(const Mat9& L, Vec9 b) {
  for (int i = 0; i < 9; ++i) {
    for (int k = 0; k < i; ++k) b(i) -= L(i, k) * b(k);
    b(i) /= L(i, i);
  }
  for (int i = 8; i >= 0; --i) {
    for (int k = i + 1; k < 9; ++k) b(i) -= L(k, i) * b(k);
    b(i) /= L(i, i);
  }
  return b;
}

// Sylvester's criterion for the symmetric C stored in x.
bool IsPositiveDefinite(const Vec9& x) {
  const double m2 = x(0) * x(1) - x(3) * x(3);
  const double det = x(0) * (x(1) * x(2) - x(5) * x(5)) - x(3) * (x(3) * x(2) - x(5) * x(4)) +
                     x(4) * (x(3) * x(5) - x(1) * x(4));
  return x(0) > 0 && m2 > 0 && det > 0;
}

// Inverse of the symmetric C stored in x (adjugate; C is well conditioned in the working frame).
Eigen::Matrix3d SymInverse(const Vec9& x) {
  Eigen::Matrix3d adj;
  adj(0, 0) = x(1) * x(2) - x(5) * x(5);
  adj(1, 1) = x(0) * x(2) - x(4) * x(4);
  adj(2, 2) = x(0) * x(1) - x(3) * x(3);
  adj(0, 1) = adj(1, 0) = x(4) * x(5) - x(3) * x(2);
  adj(0, 2) = adj(2, 0) = x(3) * x(5) - x(4) * x(1);
  adj(1, 2) = adj(2, 1) = x(3) * x(4) - x(0) * x(5);
  const double det = x(0) * adj(0, 0) + x(3) * adj(0, 1) + x(4) * adj(0, 2);
  return adj / det;
}

// ---- The Lorentz cone Q = {(x0, x1) : x0 >= ||x1||}, x1 in R^3, and its Jordan algebra. ----
// J = diag(1, -1, -1, -1); det(x) = x^T J x; Jordan product x o y = (x.y, x0 y1 + y0 x1); the
// quadratic representation P(x) = 2 x x^T - det(x) J; x^-1 = J x / det(x).
//
// Nesterov-Todd scaling of a cone pair (s, z) (L. Vandenberghe, "The CVXOPT linear and quadratic
// cone program solvers", 2010, section 4): with sb = s / sqrt(det s), zb = z / sqrt(det z),
// gamma = sqrt((1 + sb.zb) / 2), the scaling point wb = (sb + J zb) / (2 gamma) satisfies
// P(wb) zb = sb and det(wb) = 1; its square root v = (wb + e) / sqrt(2 (wb0 + 1)) gives
//   W = beta (2 v v^T - J),  W^-1 = (2 J v v^T J - J) / beta,  beta = (det s / det z)^(1/4),
//   W^-2 = beta^-2 P(wb^-1) = beta^-2 (2 q q^T - J),  q = J wb,
// and W z = W^-1 s = lambda, the scaled point.
//
// Newton system (s = h - G x, the primal slack; z the dual; f = -log det C):
//   dual residual       r_x = grad f + G^T z
//   linearized          W dz + W^-1 ds = r_c,   r_c = lambda \ (sigma mu e - lambda o lambda - corr)
//   reduced             (hess f + G^T W^-2 G) dx = -r_x - G^T W^-1 r_c,
//                       ds = -G dx,  dz = W^-1 r_c - W^-2 ds.
// For face i, G_i x = (a_i.d, -C a_i), so G^T W^-2 G splits into the rank-one term
// 2 beta^-2 (G^T q)(G^T q)^T and beta^-2 (||dC a||^2 - (a.dd)^2), whose sum over faces depends on
// S = sum_i beta_i^-2 a_i a_i^T alone.

// Gradient (6 entries) and Hessian (6 x 6) of f(C) = -log det C in the c parametrization,
// from B = C^-1: df = -tr(B dC), d2f = tr(B dC B dC).
void LogDetDerivatives(const Eigen::Matrix3d& B, Vec9* grad, Mat9* H) {
  grad->setZero();
  H->setZero();
  for (int k = 0; k < 6; ++k) {
    (*grad)(k) = kP[k] == kQ[k] ? -B(kP[k], kP[k]) : -2 * B(kP[k], kQ[k]);
  }
  // tr(B E_k B E_l) with E_k = sum over (p, q) in T_k of e_p e_q^T: sum of B(t, p) B(q, r) over
  // (p, q) in T_k and (r, t) in T_l.
  for (int k = 0; k < 6; ++k) {
    for (int l = k; l < 6; ++l) {
      double sum = 0;
      const int nk = kP[k] == kQ[k] ? 1 : 2;
      const int nl = kP[l] == kQ[l] ? 1 : 2;
      for (int ik = 0; ik < nk; ++ik) {
        const int p = ik == 0 ? kP[k] : kQ[k];
        const int q = ik == 0 ? kQ[k] : kP[k];
        for (int il = 0; il < nl; ++il) {
          const int r = il == 0 ? kP[l] : kQ[l];
          const int t = il == 0 ? kQ[l] : kP[l];
          sum += B(t, p) * B(q, r);
        }
      }
      (*H)(k, l) = sum;
      (*H)(l, k) = sum;
    }
  }
}

// The 6 x 6 matrix of dC -> tr(dC S dC) = sum_i w_i ||dC a_i||^2 for S = sum_i w_i a_i a_i^T.
void AddTraceForm(const Eigen::Matrix3d& S, Mat9* H) {
  for (int k = 0; k < 6; ++k) {
    for (int l = k; l < 6; ++l) {
      // tr(E_k S E_l) = sum over (p, q) in T_k, (r, t) in T_l of [t == p] S(q, r).
      double sum = 0;
      const int nk = kP[k] == kQ[k] ? 1 : 2;
      const int nl = kP[l] == kQ[l] ? 1 : 2;
      for (int ik = 0; ik < nk; ++ik) {
        const int p = ik == 0 ? kP[k] : kQ[k];
        const int q = ik == 0 ? kQ[k] : kP[k];
        for (int il = 0; il < nl; ++il) {
          const int r = il == 0 ? kP[l] : kQ[l];
          const int t = il == 0 ? kQ[l] : kP[l];
          if (t == p) sum += S(q, r);
        }
      }
      (*H)(k, l) += sum;
      if (l != k) (*H)(l, k) += sum;
    }
  }
}

void ValidateOptions(const MvieOptions& o) {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("SolveMvie: option " + what);
  };
  if (!(o.tolerance > 0 && o.tolerance <= 0.1)) {
    fail("tolerance = " + std::to_string(o.tolerance) + ", expected a value in (0, 0.1]");
  }
  if (o.max_iterations < 1) {
    fail("max_iterations = " + std::to_string(o.max_iterations) + ", expected >= 1");
  }
  if (!(o.step_fraction > 0 && o.step_fraction < 1)) {
    fail("step_fraction = " + std::to_string(o.step_fraction) + ", expected a value in (0, 1)");
  }
  if (!(o.warm_start_shrink > 0 && o.warm_start_shrink < 1)) {
    fail("warm_start_shrink = " + std::to_string(o.warm_start_shrink) +
         ", expected a value in (0, 1)");
  }
  if (!(o.min_radius > 0) || !std::isfinite(o.min_radius)) {
    fail("min_radius = " + std::to_string(o.min_radius) + ", expected a finite value > 0");
  }
  if (!(o.max_radius > o.min_radius)) {
    fail("max_radius = " + std::to_string(o.max_radius) + ", expected a value > min_radius");
  }
}

struct Faces {
  std::vector<Eigen::Vector3d> a;  // unit normals
  std::vector<double> b;
};

Faces NormalizeFaces(const Eigen::Ref<const Eigen::MatrixX3d>& A,
                     const Eigen::Ref<const Eigen::VectorXd>& b) {
  if (A.rows() != b.size()) {
    throw std::invalid_argument("SolveMvie: A has " + std::to_string(A.rows()) +
                                " rows but b has " + std::to_string(b.size()) + " entries");
  }
  Faces f;
  const int m = static_cast<int>(A.rows());
  f.a.resize(m);
  f.b.resize(m);
  for (int i = 0; i < m; ++i) {
    const Eigen::Vector3d a = A.row(i).transpose();
    if (!a.allFinite() || !std::isfinite(b(i))) {
      throw std::invalid_argument("SolveMvie: row " + std::to_string(i) +
                                  " of A or b is not finite, expected finite values");
    }
    const double n = a.norm();
    if (!(n >= 1e-12)) {
      throw std::invalid_argument("SolveMvie: row " + std::to_string(i) +
                                  " of A has norm below 1e-12, expected a nonzero face normal");
    }
    f.a[i] = a / n;
    f.b[i] = b(i) / n;
  }
  return f;
}

// The affine frame x = T y + t the iteration runs in (T symmetric positive definite).
struct Frame {
  Eigen::Matrix3d T;
  Eigen::Vector3d t;
  double theta;  // start: the ball of radius theta at the origin of the frame
};

// The cold start: the Chebyshev centre (an LP) moved to the analytic centre of the faces by
// Newton steps (with exact line search) on -sum log(b_i - a_i.x), and the Dikin ellipsoid there, {x : sum_i (a_i.(x -
// x0))^2 / s_i^2 <= 1}, which lies inside the polytope (each term is at most 1) and has its
// shape: at the analytic centre the polytope lies inside m times it. Newton steps and the Dikin
// matrix use a QR factorization of M = [a_i^T / s_i] (never M^T M), so thin polytopes keep
// their accuracy. Returns false with a status if the polytope has no interior or is unbounded
// (the normals do not span R^3, or it holds a ball of radius max_radius).
bool ColdStart(const Faces& f, const MvieOptions& options, Eigen::Matrix3d* C0,
               Eigen::Vector3d* x0, MvieStatus* status) {
  const int m = static_cast<int>(f.b.size());
  Eigen::MatrixXd A(m, 3);
  Eigen::VectorXd b(m);
  for (int i = 0; i < m; ++i) {
    A.row(i) = f.a[i].transpose();
    b(i) = f.b[i];
  }
  Eigen::VectorXd xc;
  const double radius = -geometry::MinimumMaxViolation(A, b, options.max_radius, &xc);
  if (!(radius > options.min_radius)) {
    *status = MvieStatus::kEmpty;
    return false;
  }
  if (radius >= options.max_radius || m < 3) {
    *status = MvieStatus::kUnbounded;
    return false;
  }
  Eigen::Vector3d x = xc.head<3>();
  Eigen::MatrixX3d M(m, 3);
  Eigen::ColPivHouseholderQR<Eigen::MatrixX3d> qr;
  const Eigen::VectorXd minus_one = -Eigen::VectorXd::Ones(m);
  for (int it = 0;; ++it) {
    for (int i = 0; i < m; ++i) M.row(i) = f.a[i].transpose() / (b(i) - f.a[i].dot(x));
    qr.compute(M);
    qr.setThreshold(1e-13);
    if (qr.rank() < 3) {
      *status = MvieStatus::kUnbounded;
      return false;
    }
    if (it == 30) break;
    // Newton direction: least-squares solution of M dx = -1 (M^T M dx = -M^T 1 = -gradient).
    const Eigen::Vector3d dx = qr.solve(minus_one);
    const double decrement = (M * dx).norm();
    if (!dx.allFinite()) break;
    // Exact line search on psi(alpha) = -sum log(s_i - alpha c_i), c_i = a_i.dx, by safeguarded
    // 1-D Newton in [0, alpha_max): far from the centre a full or damped step is much too short.
    Eigen::VectorXd sl(m), c(m);
    double alpha_max = kInf;
    for (int i = 0; i < m; ++i) {
      sl(i) = b(i) - f.a[i].dot(x);
      c(i) = f.a[i].dot(dx);
      if (c(i) > 0) alpha_max = std::min(alpha_max, sl(i) / c(i));
    }
    double lo = 0, hi = alpha_max, alpha = std::min(1.0, 0.5 * alpha_max);
    for (int k = 0; k < 40; ++k) {
      const Eigen::ArrayXd r = c.array() / (sl.array() - alpha * c.array());
      const double d1 = r.sum(), d2 = r.square().sum();
      if (d1 > 0) hi = alpha; else lo = alpha;
      double next = alpha - d1 / d2;
      if (!(next > lo && next < hi)) next = std::isfinite(hi) ? 0.5 * (lo + hi) : 2 * alpha;
      if (std::abs(next - alpha) <= 1e-9 * alpha) break;
      alpha = next;
    }
    x += alpha * dx;
    if (decrement < 1e-3) {
      // Factorize at the final point.
      for (int i = 0; i < m; ++i) M.row(i) = f.a[i].transpose() / (b(i) - f.a[i].dot(x));
      qr.compute(M);
      if (qr.rank() < 3) {
        *status = MvieStatus::kUnbounded;
        return false;
      }
      break;
    }
  }
  for (int i = 0; i < m; ++i) {
    if (!(b(i) - f.a[i].dot(x) > 0)) {  // never expected; fall back to the Chebyshev ball
      *C0 = radius * Eigen::Matrix3d::Identity();
      *x0 = xc.head<3>();
      return true;
    }
  }
  // Dikin ellipsoid {x0 + K u}, M P = Q R  =>  M^T M = P R^T R P^T  =>  K = P R^-1; its symmetric
  // form is the polar factor U S U^T of K = U S V^T.
  const Eigen::Matrix3d R = qr.matrixR().topLeftCorner<3, 3>().triangularView<Eigen::Upper>();
  const Eigen::Matrix3d K =
      qr.colsPermutation() * R.triangularView<Eigen::Upper>().solve(Eigen::Matrix3d::Identity());
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(K, Eigen::ComputeFullU);
  *C0 = svd.matrixU() * svd.singularValues().asDiagonal() * svd.matrixU().transpose();
  *C0 = 0.5 * (*C0 + C0->transpose()).eval();
  *x0 = x;
  return true;
}

// The frame of a warm-start ellipsoid, if its centre is strictly inside.
bool WarmFrame(const Faces& f, const Eigen::Matrix3d& C0, const Eigen::Vector3d& d0,
               const MvieOptions& options, Frame* frame) {
  double scale = kInf;  // largest s with s C0 + d0 inside
  for (size_t i = 0; i < f.b.size(); ++i) {
    const double slack = f.b[i] - f.a[i].dot(d0);
    if (!(slack > 0)) return false;
    scale = std::min(scale, slack / (C0 * f.a[i]).norm());
  }
  if (!(scale > 0) || !std::isfinite(scale)) return false;
  frame->T = C0;
  frame->t = d0;
  frame->theta = options.warm_start_shrink * scale;
  return true;
}

// ---- Per-face kernels, written once for one face (double) and for two faces at once
// (Eigen::Array2d: one SSE2 / NEON register), so that the per-face arithmetic, nearly all of the
// work, runs two lanes wide. ----

using P2 = Eigen::Array2d;

inline double Load(const double* p, double) { return *p; }
inline P2 Load(const double* p, const P2&) { return Eigen::Map<const P2>(p); }
inline void Store(double* p, double v) { *p = v; }
inline void Store(double* p, const P2& v) {
  Eigen::Map<P2> out(p);
  out = v;
}
inline double Sqrt(double x) { return std::sqrt(x); }
inline P2 Sqrt(const P2& x) { return x.sqrt(); }
inline double Min(double x, double y) { return std::min(x, y); }
inline P2 Min(const P2& x, const P2& y) { return x.min(y); }
inline double Sum(double x) { return x; }
inline double Sum(const P2& x) { return x.sum(); }
inline double MinOf(double x) { return x; }
inline double MinOf(const P2& x) { return x.minCoeff(); }
template <typename V>
V Constant(double x) {
  if constexpr (std::is_same_v<V, double>) {
    return x;
  } else {
    return V::Constant(x);
  }
}

// Largest alpha >= 0 with x + alpha dx in the cone Q (x in its interior): the first positive
// root of det(x + alpha dx) = qa alpha^2 + 2 qb alpha + qc (qc = det x > 0); +infinity if none.
// The line cannot reach -Q without passing the apex, where det = 0, so the root is the boundary
// crossing. With disc = qb^2 - qa qc the root is qc / (sqrt(disc) - qb) whenever it exists (qa
// <= 0, or qa > 0, qb < 0 and disc >= 0); this form has no cancellation.
inline double ConeStep(double x0, double x1, double x2, double x3, double d0, double d1,
                       double d2, double d3) {
  const double qa = d0 * d0 - d1 * d1 - d2 * d2 - d3 * d3;
  const double qb = x0 * d0 - x1 * d1 - x2 * d2 - x3 * d3;
  const double qc = x0 * x0 - x1 * x1 - x2 * x2 - x3 * x3;
  const double disc = qb * qb - qa * qc;
  if (qa <= 0.0 || (qb < 0.0 && disc >= 0.0)) return qc / (std::sqrt(std::max(disc, 0.0)) - qb);
  return kInf;
}

inline P2 ConeStep(const P2& x0, const P2& x1, const P2& x2, const P2& x3, const P2& d0,
                   const P2& d1, const P2& d2, const P2& d3) {
  const P2 qa = d0 * d0 - d1 * d1 - d2 * d2 - d3 * d3;
  const P2 qb = x0 * d0 - x1 * d1 - x2 * d2 - x3 * d3;
  const P2 qc = x0 * x0 - x1 * x1 - x2 * x2 - x3 * x3;
  const P2 disc = qb * qb - qa * qc;
  const P2 root = qc / (disc.max(0.0).sqrt() - qb);
  return ((qa <= 0.0) || ((qb < 0.0) && (disc >= 0.0))).select(root, P2::Constant(kInf));
}

// x0 > 0 and x0^2 > |x1|^2: strictly inside Q, without a square root.
inline bool InCone(double x0, double x1, double x2, double x3) {
  return x0 > 0.0 && x0 * x0 > x1 * x1 + x2 * x2 + x3 * x3;
}

// Per-face data in structure-of-arrays form: one column of `buffer` per quantity.
struct Columns {
  explicit Columns(int m) : m(m), buffer(static_cast<size_t>(m) * 45), gq(m, 9) {
    double* p = buffer.data();
    for (double** c : {&a0, &a1, &a2, &bb, &s0, &s1, &s2, &s3, &z0, &z1, &z2, &z3, &v0, &v1,
                       &v2, &v3, &beta, &l0, &l1, &l2, &l3, &q0, &q1, &q2, &q3, &dsa0, &dsa1,
                       &dsa2, &dsa3, &dza0, &dza1, &dza2, &dza3, &t0, &t1, &t2, &t3, &dz0,
                       &dz1, &dz2, &dz3}) {
      *c = p;
      p += m;
    }
  }
  int m;
  std::vector<double> buffer;
  // Faces (unit normals, offsets) in the working frame; slack s = (b - a.d, C a) and dual z;
  // Nesterov-Todd scaling v, beta, lambda, q = J wb; predictor directions; r_c scaled by W^-1
  // (t); the corrector's dz.
  double *a0, *a1, *a2, *bb, *s0, *s1, *s2, *s3, *z0, *z1, *z2, *z3;
  double *v0, *v1, *v2, *v3, *beta, *l0, *l1, *l2, *l3, *q0, *q1, *q2, *q3;
  double *dsa0, *dsa1, *dsa2, *dsa3, *dza0, *dza1, *dza2, *dza3;
  double *t0, *t1, *t2, *t3, *dz0, *dz1, *dz2, *dz3;
  // Row i: g_i = G_i^T q_i scaled by sqrt(2) / beta_i, so that sum_i 2 beta_i^-2 g g^T = gq^T gq.
  Eigen::Matrix<double, Eigen::Dynamic, 9> gq;
};

// Runs kernel(lane, i) over the faces: two at a time, then the last one if m is odd.
template <typename Kernel>
void ForFaces(int m, Kernel&& kernel) {
  int i = 0;
  for (; i + 1 < m; i += 2) kernel(P2(), i);
  if (i < m) kernel(0.0, i);
}

// Sums over the faces gathered by the scaling pass.
template <typename V>
struct ScalingSums {
  V gap = Constant<V>(0.0);
  V rx[9] = {Constant<V>(0.0), Constant<V>(0.0), Constant<V>(0.0), Constant<V>(0.0),
             Constant<V>(0.0), Constant<V>(0.0), Constant<V>(0.0), Constant<V>(0.0),
             Constant<V>(0.0)};
  V S[6] = {Constant<V>(0.0), Constant<V>(0.0), Constant<V>(0.0),
            Constant<V>(0.0), Constant<V>(0.0), Constant<V>(0.0)};
};

// Duality gap, sum G^T z, Nesterov-Todd scaling (see the comment on the cone algebra above) and
// the Newton matrix's face terms, for faces i (and i + 1).
template <typename V>
void ScaleFaces(Columns& c, int i, ScalingSums<V>* sum) {
  const V sa = Load(c.s0 + i, V()), sb1 = Load(c.s1 + i, V()), sb2 = Load(c.s2 + i, V()),
          sb3 = Load(c.s3 + i, V());
  const V za = Load(c.z0 + i, V()), zb1 = Load(c.z1 + i, V()), zb2 = Load(c.z2 + i, V()),
          zb3 = Load(c.z3 + i, V());
  const V ai0 = Load(c.a0 + i, V()), ai1 = Load(c.a1 + i, V()), ai2 = Load(c.a2 + i, V());
  sum->gap += sa * za + sb1 * zb1 + sb2 * zb2 + sb3 * zb3;
  sum->rx[0] -= zb1 * ai0;
  sum->rx[1] -= zb2 * ai1;
  sum->rx[2] -= zb3 * ai2;
  sum->rx[3] -= zb1 * ai1 + zb2 * ai0;
  sum->rx[4] -= zb1 * ai2 + zb3 * ai0;
  sum->rx[5] -= zb2 * ai2 + zb3 * ai1;
  sum->rx[6] += za * ai0;
  sum->rx[7] += za * ai1;
  sum->rx[8] += za * ai2;
  // sqrt(det s) and sqrt(det z), as products to avoid cancellation near the boundary.
  const V sr = Sqrt(V(sb1 * sb1 + sb2 * sb2 + sb3 * sb3));
  const V zr = Sqrt(V(zb1 * zb1 + zb2 * zb2 + zb3 * zb3));
  const V sn = Sqrt(V((sa - sr) * (sa + sr)));
  const V zn = Sqrt(V((za - zr) * (za + zr)));
  const V isn = 1.0 / sn, izn = 1.0 / zn;
  const V n0 = sa * isn, n1 = sb1 * isn, n2 = sb2 * isn, n3 = sb3 * isn;
  const V m0 = za * izn, m1 = zb1 * izn, m2 = zb2 * izn, m3 = zb3 * izn;
  // wb = (sb + J zb) / (2 gamma), gamma = sqrt((1 + sb.zb) / 2); q = J wb.
  const V ig = 0.5 / Sqrt(V(0.5 * (1.0 + n0 * m0 + n1 * m1 + n2 * m2 + n3 * m3)));
  const V w0 = (n0 + m0) * ig, w1 = (n1 - m1) * ig, w2 = (n2 - m2) * ig, w3 = (n3 - m3) * ig;
  Store(c.q0 + i, w0);
  Store(c.q1 + i, V(-w1));
  Store(c.q2 + i, V(-w2));
  Store(c.q3 + i, V(-w3));
  // v = (wb + e) / sqrt(2 (wb0 + 1)); beta = sqrt(sqrt(det s) / sqrt(det z)).
  const V r = 1.0 / Sqrt(V(2.0 * (w0 + 1.0)));
  const V e0 = (w0 + 1.0) * r, e1 = w1 * r, e2 = w2 * r, e3 = w3 * r;
  Store(c.v0 + i, e0);
  Store(c.v1 + i, e1);
  Store(c.v2 + i, e2);
  Store(c.v3 + i, e3);
  const V be = Sqrt(V(sn * izn));
  Store(c.beta + i, be);
  // lambda = W z = beta (2 (v.z) v - J z).
  const V k = 2.0 * (e0 * za + e1 * zb1 + e2 * zb2 + e3 * zb3);
  Store(c.l0 + i, V(be * (k * e0 - za)));
  Store(c.l1 + i, V(be * (k * e1 + zb1)));
  Store(c.l2 + i, V(be * (k * e2 + zb2)));
  Store(c.l3 + i, V(be * (k * e3 + zb3)));
  // Newton matrix terms: W^-2 = beta^-2 (2 q q^T - J). The rank-one parts go to gq; the -J
  // parts, beta^-2 (||dC a||^2 - (a.dd)^2), sum to S = sum_i beta_i^-2 a_i a_i^T.
  const V ib = 1.0 / be;
  const V wt = ib * ib;
  const V g = std::sqrt(2.0) * ib;
  const V p1 = -w1, p2 = -w2, p3 = -w3;
  double* gq = c.gq.data();
  const int m = c.m;
  Store(gq + 0 * m + i, V(-(p1 * ai0) * g));
  Store(gq + 1 * m + i, V(-(p2 * ai1) * g));
  Store(gq + 2 * m + i, V(-(p3 * ai2) * g));
  Store(gq + 3 * m + i, V(-(p1 * ai1 + p2 * ai0) * g));
  Store(gq + 4 * m + i, V(-(p1 * ai2 + p3 * ai0) * g));
  Store(gq + 5 * m + i, V(-(p2 * ai2 + p3 * ai1) * g));
  Store(gq + 6 * m + i, V(w0 * ai0 * g));
  Store(gq + 7 * m + i, V(w0 * ai1 * g));
  Store(gq + 8 * m + i, V(w0 * ai2 * g));
  sum->S[0] += wt * ai0 * ai0;
  sum->S[1] += wt * ai1 * ai1;
  sum->S[2] += wt * ai2 * ai2;
  sum->S[3] += wt * ai0 * ai1;
  sum->S[4] += wt * ai0 * ai2;
  sum->S[5] += wt * ai1 * ai2;
}

// ds = -G dx = (-(a.dd), dC a) and dz = base - W^-2 ds (base = -z for the predictor, t for the
// corrector), stored in (ds_out, dz_out); returns the step to the cones' boundary.
template <typename V>
V Directions(Columns& c, int i, const Vec9& dx, const double* const base[4], bool negate_base,
             double* const ds_out[4], double* const dz_out[4]) {
  const V ai0 = Load(c.a0 + i, V()), ai1 = Load(c.a1 + i, V()), ai2 = Load(c.a2 + i, V());
  const V d0 = -(ai0 * dx(6) + ai1 * dx(7) + ai2 * dx(8));
  const V d1 = dx(0) * ai0 + dx(3) * ai1 + dx(4) * ai2;
  const V d2 = dx(3) * ai0 + dx(1) * ai1 + dx(5) * ai2;
  const V d3 = dx(4) * ai0 + dx(5) * ai1 + dx(2) * ai2;
  const V be = Load(c.beta + i, V());
  const V wt = 1.0 / (be * be);
  const V q0 = Load(c.q0 + i, V()), q1 = Load(c.q1 + i, V()), q2 = Load(c.q2 + i, V()),
          q3 = Load(c.q3 + i, V());
  const V k = 2.0 * (q0 * d0 + q1 * d1 + q2 * d2 + q3 * d3);
  const double sign = negate_base ? -1.0 : 1.0;
  const V e0 = sign * Load(base[0] + i, V()) - wt * (k * q0 - d0);
  const V e1 = sign * Load(base[1] + i, V()) - wt * (k * q1 + d1);
  const V e2 = sign * Load(base[2] + i, V()) - wt * (k * q2 + d2);
  const V e3 = sign * Load(base[3] + i, V()) - wt * (k * q3 + d3);
  if (ds_out != nullptr) {
    Store(ds_out[0] + i, d0);
    Store(ds_out[1] + i, d1);
    Store(ds_out[2] + i, d2);
    Store(ds_out[3] + i, d3);
  }
  Store(dz_out[0] + i, e0);
  Store(dz_out[1] + i, e1);
  Store(dz_out[2] + i, e2);
  Store(dz_out[3] + i, e3);
  const V s0 = Load(c.s0 + i, V()), s1 = Load(c.s1 + i, V()), s2 = Load(c.s2 + i, V()),
          s3 = Load(c.s3 + i, V());
  const V z0 = Load(c.z0 + i, V()), z1 = Load(c.z1 + i, V()), z2 = Load(c.z2 + i, V()),
          z3 = Load(c.z3 + i, V());
  return Min(ConeStep(s0, s1, s2, s3, d0, d1, d2, d3), ConeStep(z0, z1, z2, z3, e0, e1, e2, e3));
}

// mu_aff's sum for faces i (and i + 1).
template <typename V>
V AffineGap(Columns& c, int i, double alpha) {
  V out = Constant<V>(0.0);
  const double* s[4] = {c.s0, c.s1, c.s2, c.s3};
  const double* z[4] = {c.z0, c.z1, c.z2, c.z3};
  const double* ds[4] = {c.dsa0, c.dsa1, c.dsa2, c.dsa3};
  const double* dz[4] = {c.dza0, c.dza1, c.dza2, c.dza3};
  for (int k = 0; k < 4; ++k) {
    out += (Load(s[k] + i, V()) + alpha * Load(ds[k] + i, V())) *
           (Load(z[k] + i, V()) + alpha * Load(dz[k] + i, V()));
  }
  return out;
}

// Corrector: r_c = lambda \ (sigma mu e - lambda o lambda - (W^-1 ds_a) o (W dz_a)), and
// t = W^-1 r_c, with W^-1 y = (2 (Jv.y) Jv - J y) / beta and W y = beta (2 (v.y) v - J y).
template <typename V>
void Corrector(Columns& c, int i, double sigma_mu) {
  const V e0 = Load(c.v0 + i, V()), e1 = Load(c.v1 + i, V()), e2 = Load(c.v2 + i, V()),
          e3 = Load(c.v3 + i, V());
  const V be = Load(c.beta + i, V());
  const V ib = 1.0 / be;
  const V x0 = Load(c.dsa0 + i, V()), x1 = Load(c.dsa1 + i, V()), x2 = Load(c.dsa2 + i, V()),
          x3 = Load(c.dsa3 + i, V());
  const V y0 = Load(c.dza0 + i, V()), y1 = Load(c.dza1 + i, V()), y2 = Load(c.dza2 + i, V()),
          y3 = Load(c.dza3 + i, V());
  const V cp = 2.0 * (e0 * x0 - e1 * x1 - e2 * x2 - e3 * x3);
  const V p0 = (cp * e0 - x0) * ib, p1 = (x1 - cp * e1) * ib, p2 = (x2 - cp * e2) * ib,
          p3 = (x3 - cp * e3) * ib;
  const V cr = 2.0 * (e0 * y0 + e1 * y1 + e2 * y2 + e3 * y3);
  const V r0 = be * (cr * e0 - y0), r1 = be * (cr * e1 + y1), r2 = be * (cr * e2 + y2),
          r3 = be * (cr * e3 + y3);
  const V la = Load(c.l0 + i, V()), lb1 = Load(c.l1 + i, V()), lb2 = Load(c.l2 + i, V()),
          lb3 = Load(c.l3 + i, V());
  // w = sigma mu e - lambda o lambda - p o r (x o y = (x.y, x0 y1 + y0 x1)).
  const V w0 = sigma_mu - (la * la + lb1 * lb1 + lb2 * lb2 + lb3 * lb3) -
               (p0 * r0 + p1 * r1 + p2 * r2 + p3 * r3);
  const V w1 = -2.0 * la * lb1 - (p0 * r1 + r0 * p1);
  const V w2 = -2.0 * la * lb2 - (p0 * r2 + r0 * p2);
  const V w3 = -2.0 * la * lb3 - (p0 * r3 + r0 * p3);
  // r_c = lambda \ w: rc0 = (l0 w0 - l1.w1) / det(lambda), rc1 = (w1 - rc0 l1) / l0.
  const V ln = Sqrt(V(lb1 * lb1 + lb2 * lb2 + lb3 * lb3));
  const V k0 = (la * w0 - lb1 * w1 - lb2 * w2 - lb3 * w3) / ((la - ln) * (la + ln));
  const V il = 1.0 / la;
  const V k1 = (w1 - k0 * lb1) * il, k2 = (w2 - k0 * lb2) * il, k3 = (w3 - k0 * lb3) * il;
  const V ct = 2.0 * (e0 * k0 - e1 * k1 - e2 * k2 - e3 * k3);
  Store(c.t0 + i, V((ct * e0 - k0) * ib));
  Store(c.t1 + i, V((k1 - ct * e1) * ib));
  Store(c.t2 + i, V((k2 - ct * e2) * ib));
  Store(c.t3 + i, V((k3 - ct * e3) * ib));
}

MvieResult Solve(const Faces& world, const Frame& frame, const MvieOptions& options) {
  const int m = static_cast<int>(world.b.size());
  MvieResult result;
  Columns c(m);
  double *a0 = c.a0, *a1 = c.a1, *a2 = c.a2, *bb = c.bb;
  double *s0 = c.s0, *s1 = c.s1, *s2 = c.s2, *s3 = c.s3;
  double *z0 = c.z0, *z1 = c.z1, *z2 = c.z2, *z3 = c.z3;

  // Faces in the frame: a.(T y + t) <= b  <=>  (T a).y <= b - a.t, normalized.
  for (int i = 0; i < m; ++i) {
    const Eigen::Vector3d Ta = frame.T * world.a[i];
    const double n = Ta.norm();
    a0[i] = Ta(0) / n;
    a1[i] = Ta(1) / n;
    a2[i] = Ta(2) / n;
    bb[i] = (world.b[i] - world.a[i].dot(frame.t)) / n;
  }

  Vec9 x = Vec9::Zero();
  x(0) = x(1) = x(2) = frame.theta;
  // s = h - G x = (b - a.d, C a).
  auto set_slack = [&](const Vec9& xx) {
    for (int i = 0; i < m; ++i) {
      s0[i] = bb[i] - a0[i] * xx(6) - a1[i] * xx(7) - a2[i] * xx(8);
      s1[i] = xx(0) * a0[i] + xx(3) * a1[i] + xx(4) * a2[i];
      s2[i] = xx(3) * a0[i] + xx(1) * a1[i] + xx(5) * a2[i];
      s3[i] = xx(4) * a0[i] + xx(5) * a1[i] + xx(2) * a2[i];
    }
  };
  // sum_i G_i^T y_i for a cone-valued column y: c-part -(y1^T E_k a), d-part y0 a.
  auto sum_gt = [&](const double* y0, const double* y1, const double* y2, const double* y3) {
    Vec9 r = Vec9::Zero();
    for (int i = 0; i < m; ++i) {
      r(0) -= y1[i] * a0[i];
      r(1) -= y2[i] * a1[i];
      r(2) -= y3[i] * a2[i];
      r(3) -= y1[i] * a1[i] + y2[i] * a0[i];
      r(4) -= y1[i] * a2[i] + y3[i] * a0[i];
      r(5) -= y2[i] * a2[i] + y3[i] * a1[i];
      r(6) += y0[i] * a0[i];
      r(7) += y0[i] * a1[i];
      r(8) += y0[i] * a2[i];
    }
    return r;
  };

  // Dual start on the central path of the start point (z = mu s^-1 = mu J s / det s), mu fitted
  // to the dual residual of the log-det gradient.
  set_slack(x);
  Vec9 grad;
  Mat9 H;
  LogDetDerivatives(SymInverse(x), &grad, &H);
  {
    for (int i = 0; i < m; ++i) {
      const double w = 1.0 / (s0[i] * s0[i] - s1[i] * s1[i] - s2[i] * s2[i] - s3[i] * s3[i]);
      z0[i] = s0[i] * w;
      z1[i] = -s1[i] * w;
      z2[i] = -s2[i] * w;
      z3[i] = -s3[i] * w;
    }
    const Vec9 h = sum_gt(z0, z1, z2, z3);
    double mu0 = -grad.dot(h) / h.squaredNorm();
    if (!(mu0 > 0) || !std::isfinite(mu0)) mu0 = 1.0;
    mu0 = std::clamp(mu0, 1e-3, 1e3);
    for (int i = 0; i < m; ++i) {
      z0[i] *= mu0;
      z1[i] *= mu0;
      z2[i] *= mu0;
      z3[i] *= mu0;
    }
  }

  double* const dsa[4] = {c.dsa0, c.dsa1, c.dsa2, c.dsa3};
  double* const dza[4] = {c.dza0, c.dza1, c.dza2, c.dza3};
  double* const dz[4] = {c.dz0, c.dz1, c.dz2, c.dz3};
  const double* const zcol[4] = {c.z0, c.z1, c.z2, c.z3};
  const double* const tcol[4] = {c.t0, c.t1, c.t2, c.t3};

  result.status = MvieStatus::kIterationLimit;
  int it = 0;
  for (;; ++it) {
    LogDetDerivatives(SymInverse(x), &grad, &H);
    // One pass over the faces: duality gap, dual residual, scaling, Newton matrix face terms.
    ScalingSums<P2> pair_sums;
    ScalingSums<double> one_sums;
    ForFaces(m, [&](auto lane, int i) {
      if constexpr (std::is_same_v<decltype(lane), P2>) {
        ScaleFaces(c, i, &pair_sums);
      } else {
        ScaleFaces(c, i, &one_sums);
      }
    });
    Vec9 rx = grad;
    for (int k = 0; k < 9; ++k) rx(k) += Sum(pair_sums.rx[k]) + one_sums.rx[k];
    const double gap = Sum(pair_sums.gap) + one_sums.gap;
    double S6[6];
    for (int k = 0; k < 6; ++k) S6[k] = Sum(pair_sums.S[k]) + one_sums.S[k];
    result.duality_gap = gap;
    // Dual residual made scale free: the C-part as a matrix gradient R times C, the d-part times
    // C (both dimensionless; O(1) at the start, where C = theta I).
    const Eigen::Matrix3d Cx = SymFromVec(x);
    Eigen::Matrix3d R;
    R << rx(0), 0.5 * rx(3), 0.5 * rx(4), 0.5 * rx(3), rx(1), 0.5 * rx(5), 0.5 * rx(4),
        0.5 * rx(5), rx(2);
    const double residual = std::max((Cx * R).cwiseAbs().maxCoeff(),
                                     (Cx * rx.tail<3>()).cwiseAbs().maxCoeff());
    if (gap <= options.tolerance && residual <= options.tolerance) {
      result.status = MvieStatus::kOptimal;
      break;
    }
    if (!std::isfinite(gap)) {
      result.status = MvieStatus::kNumericalFailure;
      break;
    }
    if (std::max({x(0), x(1), x(2)}) * frame.T.norm() > options.max_radius) {
      result.status = MvieStatus::kUnbounded;
      break;
    }
    if (it >= options.max_iterations) break;
    const double mu = gap / m;

    H.noalias() += c.gq.transpose().lazyProduct(c.gq);
    Eigen::Matrix3d S;
    S << S6[0], S6[3], S6[4], S6[3], S6[1], S6[5], S6[4], S6[5], S6[2];
    AddTraceForm(S, &H);
    H.bottomRightCorner<3, 3>() -= S;
    Mat9 factor;
    if (!Cholesky9(H, &factor)) {
      result.status = MvieStatus::kNumericalFailure;
      break;
    }

    // Predictor (affine scaling): r_c = -lambda, right-hand side -grad f,
    // ds_a = -G dx_a, dz_a = -z - W^-2 ds_a. (Positive definiteness of C is not part of the step
    // bound; the step below backtracks if needed.)
    const Vec9 dxa = CholeskySolve9(factor, -grad);
    double alpha_a = 1.0;
    ForFaces(m, [&](auto lane, int i) {
      using V = decltype(lane);
      alpha_a = std::min(alpha_a, MinOf(Directions<V>(c, i, dxa, zcol, true, dsa, dza)));
    });
    double mu_aff = 0.0;
    ForFaces(m, [&](auto lane, int i) {
      using V = decltype(lane);
      mu_aff += Sum(AffineGap<V>(c, i, alpha_a));
    });
    mu_aff /= m;
    const double sigma = std::clamp(std::pow(std::max(mu_aff, 0.0) / mu, 3), 0.0, 1.0);

    ForFaces(m, [&](auto lane, int i) {
      using V = decltype(lane);
      Corrector<V>(c, i, sigma * mu);
    });
    const Vec9 dx = CholeskySolve9(factor, -rx - sum_gt(c.t0, c.t1, c.t2, c.t3));
    if (!dx.allFinite()) {
      result.status = MvieStatus::kNumericalFailure;
      break;
    }
    // ds = -G dx (not stored: the step recomputes the slack), dz = t - W^-2 ds; the step to
    // the cones' boundary.
    double alpha = kInf;
    ForFaces(m, [&](auto lane, int i) {
      using V = decltype(lane);
      alpha = std::min(alpha, MinOf(Directions<V>(c, i, dx, tcol, false, nullptr, dz)));
    });
    alpha = std::min(1.0, options.step_fraction * alpha);
    double *dz0 = c.dz0, *dz1 = c.dz1, *dz2 = c.dz2, *dz3 = c.dz3;
    // Take the step, then check strict feasibility exactly with the slack recomputed from the
    // new point (round-off could put a cone on its boundary, and C must stay positive
    // definite); halve the step until all of it holds.
    bool ok = false;
    for (int tries = 0; tries < 30 && !ok; ++tries, alpha *= 0.5) {
      const Vec9 xn = x + alpha * dx;
      if (!IsPositiveDefinite(xn)) continue;
      ok = true;
      for (int i = 0; i < m && ok; ++i) {
        ok = InCone(z0[i] + alpha * dz0[i], z1[i] + alpha * dz1[i], z2[i] + alpha * dz2[i],
                    z3[i] + alpha * dz3[i]) &&
             InCone(bb[i] - a0[i] * xn(6) - a1[i] * xn(7) - a2[i] * xn(8),
                    xn(0) * a0[i] + xn(3) * a1[i] + xn(4) * a2[i],
                    xn(3) * a0[i] + xn(1) * a1[i] + xn(5) * a2[i],
                    xn(4) * a0[i] + xn(5) * a1[i] + xn(2) * a2[i]);
      }
      if (ok) {
        x = xn;
        set_slack(x);
        for (int i = 0; i < m; ++i) {
          z0[i] += alpha * dz0[i];
          z1[i] += alpha * dz1[i];
          z2[i] += alpha * dz2[i];
          z3[i] += alpha * dz3[i];
        }
      }
    }
    if (!ok) {
      result.status = MvieStatus::kNumericalFailure;
      break;
    }
  }
  result.iterations = it;

  // Back to the world frame: the ellipsoid {T (C~ u + d~) + t}; its symmetric shape matrix is
  // the polar factor of K = T C~ (K = U S V^T -> C = U S U^T), computed by SVD without squaring.
  const Eigen::Matrix3d Ct = SymFromVec(x);
  const Eigen::Matrix3d K = frame.T * Ct;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(K, Eigen::ComputeFullU);
  const Eigen::Matrix3d& U = svd.matrixU();
  result.C = U * svd.singularValues().asDiagonal() * U.transpose();
  result.C = 0.5 * (result.C + result.C.transpose()).eval();
  result.d = frame.T * x.tail<3>() + frame.t;
  // The iterate is strictly inside in the working frame; the change of frame rounds. Check the
  // world ellipsoid with a margin of a few ulps of each term (so that any evaluation of
  // ||C a|| + a.d - b finds it negative) and scale C about d where the rounding ate the slack.
  double scale = 1.0;
  for (int i = 0; i < m; ++i) {
    const Eigen::Vector3d& a = world.a[i];
    const double ad = a.dot(result.d);
    const double ca = (result.C * a).norm();
    const double margin = 4 * std::numeric_limits<double>::epsilon() *
                          (std::abs(world.b[i]) + std::abs(ad) + ca);
    const double room = world.b[i] - ad - margin;
    if (!(room > 0)) {
      scale = 0;
      break;
    }
    if (ca > room) scale = std::min(scale, room / ca);
  }
  if (scale < 1.0) {
    if (!(scale > 0.5)) {  // never expected: the frame change cannot cost half the ellipsoid
      result.status = MvieStatus::kNumericalFailure;
    }
    scale = std::max(scale, 0.0);
    result.C *= scale;
    result.log_det = std::log(svd.singularValues().prod()) + 3 * std::log(scale);
  } else {
    result.log_det = std::log(svd.singularValues().prod());
  }
  result.volume = 4.0 / 3.0 * std::numbers::pi * std::exp(result.log_det);
  return result;
}

}  // namespace

MvieResult SolveMvie(const Eigen::Ref<const Eigen::MatrixX3d>& A,
                     const Eigen::Ref<const Eigen::VectorXd>& b, const MvieOptions& options) {
  ValidateOptions(options);
  const Faces faces = NormalizeFaces(A, b);
  Frame frame;
  MvieResult result;
  result.log_det = -kInf;
  if (faces.b.empty()) {
    result.status = MvieStatus::kUnbounded;
    return result;
  }
  Eigen::Matrix3d C0;
  Eigen::Vector3d d0;
  if (!ColdStart(faces, options, &C0, &d0, &result.status)) return result;
  if (!WarmFrame(faces, C0, d0, options, &frame)) {
    result.status = MvieStatus::kNumericalFailure;
    return result;
  }
  return Solve(faces, frame, options);
}

MvieResult SolveMvie(const Eigen::Ref<const Eigen::MatrixX3d>& A,
                     const Eigen::Ref<const Eigen::VectorXd>& b, const Eigen::Matrix3d& C0,
                     const Eigen::Vector3d& d0, const MvieOptions& options) {
  ValidateOptions(options);
  if (!C0.allFinite() || !d0.allFinite()) {
    throw std::invalid_argument("SolveMvie: warm start C0 or d0 is not finite");
  }
  const double asym = (C0 - C0.transpose()).norm();
  Eigen::LLT<Eigen::Matrix3d> llt(0.5 * (C0 + C0.transpose()));
  if (asym > 1e-9 * C0.norm() || llt.info() != Eigen::Success ||
      llt.matrixL().toDenseMatrix().diagonal().minCoeff() <= 0) {
    throw std::invalid_argument("SolveMvie: warm start C0 is not symmetric positive definite");
  }
  const Faces faces = NormalizeFaces(A, b);
  MvieResult result;
  result.log_det = -kInf;
  if (faces.b.empty()) {
    result.status = MvieStatus::kUnbounded;
    return result;
  }
  Frame frame;
  if (WarmFrame(faces, 0.5 * (C0 + C0.transpose()), d0, options, &frame)) {
    result = Solve(faces, frame, options);
    result.warm_started = true;
    return result;
  }
  Eigen::Matrix3d Cc;
  Eigen::Vector3d dc;
  if (!ColdStart(faces, options, &Cc, &dc, &result.status)) return result;
  if (!WarmFrame(faces, Cc, dc, options, &frame)) {
    result.status = MvieStatus::kNumericalFailure;
    return result;
  }
  return Solve(faces, frame, options);
}

}  // namespace clutterfly::regions
