#include "clutterfly/regions/mvie.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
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

// x0 > 0 and x0^2 > |x1|^2: strictly inside Q, without a square root.
inline bool InCone(double x0, double x1, double x2, double x3) {
  return x0 > 0.0 && x0 * x0 > x1 * x1 + x2 * x2 + x3 * x3;
}

// Per-face data in structure-of-arrays form: one column of `buffer` per quantity.
class FaceArrays {
 public:
  enum : int {
    kA0, kA1, kA2, kB,
    kS0, kS1, kS2, kS3, kZ0, kZ1, kZ2, kZ3,
    kV0, kV1, kV2, kV3, kBeta, kL0, kL1, kL2, kL3, kQ0, kQ1, kQ2, kQ3,
    kDsa0, kDsa1, kDsa2, kDsa3, kDza0, kDza1, kDza2, kDza3,
    kT0, kT1, kT2, kT3, kDz0, kDz1, kDz2, kDz3,
    kNumColumns
  };
  explicit FaceArrays(int m) : m_(m), buffer_(static_cast<size_t>(m) * kNumColumns) {}
  double* operator()(int k) { return buffer_.data() + static_cast<size_t>(k) * m_; }

 private:
  int m_;
  std::vector<double> buffer_;
};

MvieResult Solve(const Faces& world, const Frame& frame, const MvieOptions& options) {
  using F = FaceArrays;
  const int m = static_cast<int>(world.b.size());
  MvieResult result;
  FaceArrays f(m);
  double *a0 = f(F::kA0), *a1 = f(F::kA1), *a2 = f(F::kA2), *bb = f(F::kB);
  double *s0 = f(F::kS0), *s1 = f(F::kS1), *s2 = f(F::kS2), *s3 = f(F::kS3);
  double *z0 = f(F::kZ0), *z1 = f(F::kZ1), *z2 = f(F::kZ2), *z3 = f(F::kZ3);
  double *v0 = f(F::kV0), *v1 = f(F::kV1), *v2 = f(F::kV2), *v3 = f(F::kV3);
  double* beta = f(F::kBeta);
  double *l0 = f(F::kL0), *l1 = f(F::kL1), *l2 = f(F::kL2), *l3 = f(F::kL3);
  double *q0 = f(F::kQ0), *q1 = f(F::kQ1), *q2 = f(F::kQ2), *q3 = f(F::kQ3);
  double *dsa0 = f(F::kDsa0), *dsa1 = f(F::kDsa1), *dsa2 = f(F::kDsa2), *dsa3 = f(F::kDsa3);
  double *dza0 = f(F::kDza0), *dza1 = f(F::kDza1), *dza2 = f(F::kDza2), *dza3 = f(F::kDza3);
  double *t0 = f(F::kT0), *t1 = f(F::kT1), *t2 = f(F::kT2), *t3 = f(F::kT3);
  double *dz0 = f(F::kDz0), *dz1 = f(F::kDz1), *dz2 = f(F::kDz2), *dz3 = f(F::kDz3);
  // Row i: g_i = G_i^T q_i scaled by sqrt(2) / beta_i, so that sum_i 2 beta_i^-2 g g^T = gq^T gq.
  Eigen::Matrix<double, Eigen::Dynamic, 9> gq(m, 9);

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

  result.status = MvieStatus::kIterationLimit;
  int it = 0;
  for (;; ++it) {
    LogDetDerivatives(SymInverse(x), &grad, &H);
    // One pass over the faces: duality gap, dual residual, Nesterov-Todd scaling (see the
    // comment on the cone algebra above) and the Newton matrix's face terms.
    Vec9 rx = grad;
    double gap = 0.0;
    double S00 = 0, S11 = 0, S22 = 0, S01 = 0, S02 = 0, S12 = 0;
    for (int i = 0; i < m; ++i) {
      const double sa = s0[i], sb1 = s1[i], sb2 = s2[i], sb3 = s3[i];
      const double za = z0[i], zb1 = z1[i], zb2 = z2[i], zb3 = z3[i];
      const double ai0 = a0[i], ai1 = a1[i], ai2 = a2[i];
      gap += sa * za + sb1 * zb1 + sb2 * zb2 + sb3 * zb3;
      rx(0) -= zb1 * ai0;
      rx(1) -= zb2 * ai1;
      rx(2) -= zb3 * ai2;
      rx(3) -= zb1 * ai1 + zb2 * ai0;
      rx(4) -= zb1 * ai2 + zb3 * ai0;
      rx(5) -= zb2 * ai2 + zb3 * ai1;
      rx(6) += za * ai0;
      rx(7) += za * ai1;
      rx(8) += za * ai2;
      // sqrt(det s) and sqrt(det z), as products to avoid cancellation near the boundary.
      const double sr = std::sqrt(sb1 * sb1 + sb2 * sb2 + sb3 * sb3);
      const double zr = std::sqrt(zb1 * zb1 + zb2 * zb2 + zb3 * zb3);
      const double sn = std::sqrt((sa - sr) * (sa + sr));
      const double zn = std::sqrt((za - zr) * (za + zr));
      const double isn = 1.0 / sn, izn = 1.0 / zn;
      const double n0 = sa * isn, n1 = sb1 * isn, n2 = sb2 * isn, n3 = sb3 * isn;
      const double m0 = za * izn, m1 = zb1 * izn, m2 = zb2 * izn, m3 = zb3 * izn;
      // wb = (sb + J zb) / (2 gamma), gamma = sqrt((1 + sb.zb) / 2); q = J wb.
      const double ig = 0.5 / std::sqrt(0.5 * (1.0 + n0 * m0 + n1 * m1 + n2 * m2 + n3 * m3));
      const double w0 = (n0 + m0) * ig, w1 = (n1 - m1) * ig, w2 = (n2 - m2) * ig,
                   w3 = (n3 - m3) * ig;
      q0[i] = w0;
      q1[i] = -w1;
      q2[i] = -w2;
      q3[i] = -w3;
      // v = (wb + e) / sqrt(2 (wb0 + 1)); beta = sqrt(sqrt(det s) / sqrt(det z)).
      const double r = 1.0 / std::sqrt(2.0 * (w0 + 1.0));
      const double e0 = (w0 + 1.0) * r, e1 = w1 * r, e2 = w2 * r, e3 = w3 * r;
      v0[i] = e0;
      v1[i] = e1;
      v2[i] = e2;
      v3[i] = e3;
      const double be = std::sqrt(sn * izn);
      beta[i] = be;
      // lambda = W z = beta (2 (v.z) v - J z).
      const double c = 2.0 * (e0 * za + e1 * zb1 + e2 * zb2 + e3 * zb3);
      l0[i] = be * (c * e0 - za);
      l1[i] = be * (c * e1 + zb1);
      l2[i] = be * (c * e2 + zb2);
      l3[i] = be * (c * e3 + zb3);
      // Newton matrix terms: W^-2 = beta^-2 (2 q q^T - J). The rank-one parts go to gq; the -J
      // parts, beta^-2 (||dC a||^2 - (a.dd)^2), sum to S = sum_i beta_i^-2 a_i a_i^T.
      const double ib = 1.0 / be;
      const double wt = ib * ib;
      const double g = std::sqrt(2.0) * ib;
      const double p0 = w0, p1 = -w1, p2 = -w2, p3 = -w3;
      gq(i, 0) = -(p1 * ai0) * g;
      gq(i, 1) = -(p2 * ai1) * g;
      gq(i, 2) = -(p3 * ai2) * g;
      gq(i, 3) = -(p1 * ai1 + p2 * ai0) * g;
      gq(i, 4) = -(p1 * ai2 + p3 * ai0) * g;
      gq(i, 5) = -(p2 * ai2 + p3 * ai1) * g;
      gq(i, 6) = p0 * ai0 * g;
      gq(i, 7) = p0 * ai1 * g;
      gq(i, 8) = p0 * ai2 * g;
      S00 += wt * ai0 * ai0;
      S11 += wt * ai1 * ai1;
      S22 += wt * ai2 * ai2;
      S01 += wt * ai0 * ai1;
      S02 += wt * ai0 * ai2;
      S12 += wt * ai1 * ai2;
    }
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

    H.noalias() += gq.transpose().lazyProduct(gq);
    Eigen::Matrix3d S;
    S << S00, S01, S02, S01, S11, S12, S02, S12, S22;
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
    for (int i = 0; i < m; ++i) {
      const double d0 = -(a0[i] * dxa(6) + a1[i] * dxa(7) + a2[i] * dxa(8));
      const double d1 = dxa(0) * a0[i] + dxa(3) * a1[i] + dxa(4) * a2[i];
      const double d2 = dxa(3) * a0[i] + dxa(1) * a1[i] + dxa(5) * a2[i];
      const double d3 = dxa(4) * a0[i] + dxa(5) * a1[i] + dxa(2) * a2[i];
      const double wt = 1.0 / (beta[i] * beta[i]);
      const double c = 2.0 * (q0[i] * d0 + q1[i] * d1 + q2[i] * d2 + q3[i] * d3);
      const double e0 = -z0[i] - wt * (c * q0[i] - d0);
      const double e1 = -z1[i] - wt * (c * q1[i] + d1);
      const double e2 = -z2[i] - wt * (c * q2[i] + d2);
      const double e3 = -z3[i] - wt * (c * q3[i] + d3);
      dsa0[i] = d0;
      dsa1[i] = d1;
      dsa2[i] = d2;
      dsa3[i] = d3;
      dza0[i] = e0;
      dza1[i] = e1;
      dza2[i] = e2;
      dza3[i] = e3;
      alpha_a = std::min({alpha_a, ConeStep(s0[i], s1[i], s2[i], s3[i], d0, d1, d2, d3),
                          ConeStep(z0[i], z1[i], z2[i], z3[i], e0, e1, e2, e3)});
    }
    double mu_aff = 0.0;
    for (int i = 0; i < m; ++i) {
      mu_aff += (s0[i] + alpha_a * dsa0[i]) * (z0[i] + alpha_a * dza0[i]) +
                (s1[i] + alpha_a * dsa1[i]) * (z1[i] + alpha_a * dza1[i]) +
                (s2[i] + alpha_a * dsa2[i]) * (z2[i] + alpha_a * dza2[i]) +
                (s3[i] + alpha_a * dsa3[i]) * (z3[i] + alpha_a * dza3[i]);
    }
    mu_aff /= m;
    const double sigma = std::clamp(std::pow(std::max(mu_aff, 0.0) / mu, 3), 0.0, 1.0);

    // Corrector: r_c = lambda \ (sigma mu e - lambda o lambda - (W^-1 ds_a) o (W dz_a)), and
    // t = W^-1 r_c, with W^-1 y = (2 (Jv.y) Jv - J y) / beta and W y = beta (2 (v.y) v - J y).
    for (int i = 0; i < m; ++i) {
      const double e0 = v0[i], e1 = v1[i], e2 = v2[i], e3 = v3[i], be = beta[i], ib = 1.0 / be;
      const double cp = 2.0 * (e0 * dsa0[i] - e1 * dsa1[i] - e2 * dsa2[i] - e3 * dsa3[i]);
      const double p0 = (cp * e0 - dsa0[i]) * ib, p1 = (-cp * e1 + dsa1[i]) * ib,
                   p2 = (-cp * e2 + dsa2[i]) * ib, p3 = (-cp * e3 + dsa3[i]) * ib;
      const double cr = 2.0 * (e0 * dza0[i] + e1 * dza1[i] + e2 * dza2[i] + e3 * dza3[i]);
      const double r0 = be * (cr * e0 - dza0[i]), r1 = be * (cr * e1 + dza1[i]),
                   r2 = be * (cr * e2 + dza2[i]), r3 = be * (cr * e3 + dza3[i]);
      const double la = l0[i], lb1 = l1[i], lb2 = l2[i], lb3 = l3[i];
      // w = sigma mu e - lambda o lambda - p o r (x o y = (x.y, x0 y1 + y0 x1)).
      const double w0 = sigma * mu - (la * la + lb1 * lb1 + lb2 * lb2 + lb3 * lb3) -
                        (p0 * r0 + p1 * r1 + p2 * r2 + p3 * r3);
      const double w1 = -2.0 * la * lb1 - (p0 * r1 + r0 * p1);
      const double w2 = -2.0 * la * lb2 - (p0 * r2 + r0 * p2);
      const double w3 = -2.0 * la * lb3 - (p0 * r3 + r0 * p3);
      // r_c = lambda \ w: rc0 = (l0 w0 - l1.w1) / det(lambda), rc1 = (w1 - rc0 l1) / l0.
      const double ln = std::sqrt(lb1 * lb1 + lb2 * lb2 + lb3 * lb3);
      const double k0 = (la * w0 - lb1 * w1 - lb2 * w2 - lb3 * w3) / ((la - ln) * (la + ln));
      const double il = 1.0 / la;
      const double k1 = (w1 - k0 * lb1) * il, k2 = (w2 - k0 * lb2) * il,
                   k3 = (w3 - k0 * lb3) * il;
      const double ct = 2.0 * (e0 * k0 - e1 * k1 - e2 * k2 - e3 * k3);
      t0[i] = (ct * e0 - k0) * ib;
      t1[i] = (-ct * e1 + k1) * ib;
      t2[i] = (-ct * e2 + k2) * ib;
      t3[i] = (-ct * e3 + k3) * ib;
    }
    const Vec9 dx = CholeskySolve9(factor, -rx - sum_gt(t0, t1, t2, t3));
    if (!dx.allFinite()) {
      result.status = MvieStatus::kNumericalFailure;
      break;
    }
    // ds = -G dx, dz = t - W^-2 ds; the step to the cones' boundary.
    double alpha = kInf;
    for (int i = 0; i < m; ++i) {
      const double d0 = -(a0[i] * dx(6) + a1[i] * dx(7) + a2[i] * dx(8));
      const double d1 = dx(0) * a0[i] + dx(3) * a1[i] + dx(4) * a2[i];
      const double d2 = dx(3) * a0[i] + dx(1) * a1[i] + dx(5) * a2[i];
      const double d3 = dx(4) * a0[i] + dx(5) * a1[i] + dx(2) * a2[i];
      const double wt = 1.0 / (beta[i] * beta[i]);
      const double c = 2.0 * (q0[i] * d0 + q1[i] * d1 + q2[i] * d2 + q3[i] * d3);
      const double e0 = t0[i] - wt * (c * q0[i] - d0);
      const double e1 = t1[i] - wt * (c * q1[i] + d1);
      const double e2 = t2[i] - wt * (c * q2[i] + d2);
      const double e3 = t3[i] - wt * (c * q3[i] + d3);
      dz0[i] = e0;
      dz1[i] = e1;
      dz2[i] = e2;
      dz3[i] = e3;
      alpha = std::min({alpha, ConeStep(s0[i], s1[i], s2[i], s3[i], d0, d1, d2, d3),
                        ConeStep(z0[i], z1[i], z2[i], z3[i], e0, e1, e2, e3)});
    }
    alpha = std::min(1.0, options.step_fraction * alpha);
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
