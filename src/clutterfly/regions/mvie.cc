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

// Per-face data in structure-of-arrays form (one column of `buffer` per quantity), so that the
// per-face arithmetic, nearly all of the work, runs as vectorized array expressions.
class FaceArrays {
 public:
  using Col = Eigen::Map<Eigen::ArrayXd>;
  // Columns: normals and offsets; slack s and dual z; NT scaling v, beta, lambda, q = J wb;
  // predictor and corrector directions; scratch.
  enum : int {
    kA0, kA1, kA2, kB,
    kS0, kS1, kS2, kS3, kZ0, kZ1, kZ2, kZ3,
    kV0, kV1, kV2, kV3, kBeta, kL0, kL1, kL2, kL3, kQ0, kQ1, kQ2, kQ3,
    kDs0, kDs1, kDs2, kDs3, kDz0, kDz1, kDz2, kDz3,
    kT0, kT1, kT2, kT3, kU0, kU1, kU2, kU3, kW, kC, kE, kTmp0, kTmp1, kTmp2, kTmp3,
    kNumColumns
  };
  explicit FaceArrays(int m) : m_(m), buffer_(static_cast<size_t>(m) * kNumColumns) {}
  Col operator()(int k) { return Col(buffer_.data() + static_cast<size_t>(k) * m_, m_); }
  // The m x 9 matrix whose row i is g_i^T = (G_i^T q_i)^T scaled by sqrt(2) / beta_i.
  Eigen::MatrixXd& gq() { return gq_; }

 private:
  int m_;
  std::vector<double> buffer_;
  Eigen::MatrixXd gq_;
};

// Largest alpha >= 0 with x + alpha dx in the cone, for every face at once: the first positive
// root of det(x + alpha dx) = qa alpha^2 + 2 qb alpha + qc (qc > 0); +infinity if none. The line
// cannot reach -Q without passing the apex, where det = 0, so the root is the boundary crossing.
// With disc = qb^2 - qa qc, the root is qc / (sqrt(disc) - qb) whenever it exists (qa <= 0, or
// qa > 0, qb < 0 and disc >= 0); this form has no cancellation.
double MaxConeStep(FaceArrays& f, int x, int dx) {
  auto x0 = f(x), x1 = f(x + 1), x2 = f(x + 2), x3 = f(x + 3);
  auto d0 = f(dx), d1 = f(dx + 1), d2 = f(dx + 2), d3 = f(dx + 3);
  auto qa = f(FaceArrays::kTmp0), qb = f(FaceArrays::kTmp1), qc = f(FaceArrays::kTmp2);
  auto disc = f(FaceArrays::kTmp3);
  qa = d0 * d0 - d1 * d1 - d2 * d2 - d3 * d3;
  qb = x0 * d0 - x1 * d1 - x2 * d2 - x3 * d3;
  qc = x0 * x0 - x1 * x1 - x2 * x2 - x3 * x3;
  disc = qb * qb - qa * qc;
  const auto root = qc / (disc.max(0.0).sqrt() - qb);
  const auto exists = (qa <= 0.0) || ((qb < 0.0) && (disc >= 0.0));
  return exists.select(root, kInf).minCoeff();
}

MvieResult Solve(const Faces& world, const Frame& frame, const MvieOptions& options) {
  using F = FaceArrays;
  const int m = static_cast<int>(world.b.size());
  MvieResult result;
  FaceArrays f(m);
  auto a0 = f(F::kA0), a1 = f(F::kA1), a2 = f(F::kA2), bb = f(F::kB);
  auto s0 = f(F::kS0), s1 = f(F::kS1), s2 = f(F::kS2), s3 = f(F::kS3);
  auto z0 = f(F::kZ0), z1 = f(F::kZ1), z2 = f(F::kZ2), z3 = f(F::kZ3);
  auto v0 = f(F::kV0), v1 = f(F::kV1), v2 = f(F::kV2), v3 = f(F::kV3), beta = f(F::kBeta);
  auto l0 = f(F::kL0), l1 = f(F::kL1), l2 = f(F::kL2), l3 = f(F::kL3);
  auto q0 = f(F::kQ0), q1 = f(F::kQ1), q2 = f(F::kQ2), q3 = f(F::kQ3);
  auto ds0 = f(F::kDs0), ds1 = f(F::kDs1), ds2 = f(F::kDs2), ds3 = f(F::kDs3);
  auto dz0 = f(F::kDz0), dz1 = f(F::kDz1), dz2 = f(F::kDz2), dz3 = f(F::kDz3);
  auto t0 = f(F::kT0), t1 = f(F::kT1), t2 = f(F::kT2), t3 = f(F::kT3), wt = f(F::kW);
  auto u0 = f(F::kU0), u1 = f(F::kU1), u2 = f(F::kU2), u3 = f(F::kU3);
  auto c = f(F::kC), e = f(F::kE);  // per-face scratch scalars
  Eigen::MatrixXd& gq = f.gq();
  gq.resize(m, 9);

  // Faces in the frame: a.(T y + t) <= b  <=>  (T a).y <= b - a.t, normalized.
  for (int i = 0; i < m; ++i) {
    const Eigen::Vector3d Ta = frame.T * world.a[i];
    const double n = Ta.norm();
    a0(i) = Ta(0) / n;
    a1(i) = Ta(1) / n;
    a2(i) = Ta(2) / n;
    bb(i) = (world.b[i] - world.a[i].dot(frame.t)) / n;
  }

  Vec9 x = Vec9::Zero();
  x(0) = x(1) = x(2) = frame.theta;
  // s = (b - a.d, C a) for the point x.
  auto set_slack = [&](const Vec9& xx) {
    s0 = bb - a0 * xx(6) - a1 * xx(7) - a2 * xx(8);
    s1 = xx(0) * a0 + xx(3) * a1 + xx(4) * a2;
    s2 = xx(3) * a0 + xx(1) * a1 + xx(5) * a2;
    s3 = xx(4) * a0 + xx(5) * a1 + xx(2) * a2;
  };
  // Strictly inside every cone (no square roots: x0 > 0 and x0^2 > |x1|^2).
  auto all_in_cone = [](const auto& c0, const auto& c1, const auto& c2, const auto& c3) {
    return ((c0 > 0.0) && (c0 * c0 > c1 * c1 + c2 * c2 + c3 * c3)).all();
  };
  // G^T y summed over faces, for a cone-valued column y: c-part -(y1^T E_k a), d-part y0 a.
  auto sum_gt = [&](const auto& y0, const auto& y1, const auto& y2, const auto& y3) {
    Vec9 r;
    r(0) = -(y1 * a0).sum();
    r(1) = -(y2 * a1).sum();
    r(2) = -(y3 * a2).sum();
    r(3) = -(y1 * a1 + y2 * a0).sum();
    r(4) = -(y1 * a2 + y3 * a0).sum();
    r(5) = -(y2 * a2 + y3 * a1).sum();
    r(6) = (y0 * a0).sum();
    r(7) = (y0 * a1).sum();
    r(8) = (y0 * a2).sum();
    return r;
  };
  // ds = -G dx = (-(a.dd), dC a).
  auto set_ds = [&](const Vec9& dx) {
    ds0 = -(a0 * dx(6) + a1 * dx(7) + a2 * dx(8));
    ds1 = dx(0) * a0 + dx(3) * a1 + dx(4) * a2;
    ds2 = dx(3) * a0 + dx(1) * a1 + dx(5) * a2;
    ds3 = dx(4) * a0 + dx(5) * a1 + dx(2) * a2;
  };

  // Dual start on the central path of the start point (z = mu s^-1 = mu J s / det s), mu fitted
  // to the dual residual of the log-det gradient.
  set_slack(x);
  Vec9 grad;
  Mat9 H;
  LogDetDerivatives(SymInverse(x), &grad, &H);
  {
    wt = 1.0 / (s0 * s0 - s1 * s1 - s2 * s2 - s3 * s3);
    z0 = s0 * wt;
    z1 = -s1 * wt;
    z2 = -s2 * wt;
    z3 = -s3 * wt;
    const Vec9 h = sum_gt(z0, z1, z2, z3);
    double mu0 = -grad.dot(h) / h.squaredNorm();
    if (!(mu0 > 0) || !std::isfinite(mu0)) mu0 = 1.0;
    mu0 = std::clamp(mu0, 1e-3, 1e3);
    z0 *= mu0;
    z1 *= mu0;
    z2 *= mu0;
    z3 *= mu0;
  }

  result.status = MvieStatus::kIterationLimit;
  int it = 0;
  for (;; ++it) {
    LogDetDerivatives(SymInverse(x), &grad, &H);
    const Vec9 rx = grad + sum_gt(z0, z1, z2, z3);
    const double gap = (s0 * z0 + s1 * z1 + s2 * z2 + s3 * z3).sum();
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
    if (std::max({x(0), x(1), x(2)}) * frame.T.norm() > options.max_radius) {
      result.status = MvieStatus::kUnbounded;
      break;
    }
    if (it >= options.max_iterations) break;
    const double mu = gap / m;

    // Nesterov-Todd scaling of every face (see NtScaling for the formulas): t = s / sqrt(det s)
    // and u = z / sqrt(det z) hold the normalized pairs for a moment; beta holds sqrt(det s) and
    // e sqrt(det z) until beta = sqrt(sqrt(det s) / sqrt(det z)).
    c = (s1 * s1 + s2 * s2 + s3 * s3).sqrt();
    beta = ((s0 - c) * (s0 + c)).sqrt();
    c = (z1 * z1 + z2 * z2 + z3 * z3).sqrt();
    e = ((z0 - c) * (z0 + c)).sqrt();
    c = 1.0 / beta;
    t0 = s0 * c;
    t1 = s1 * c;
    t2 = s2 * c;
    t3 = s3 * c;
    c = 1.0 / e;
    u0 = z0 * c;
    u1 = z1 * c;
    u2 = z2 * c;
    u3 = z3 * c;
    beta = (beta / e).sqrt();
    // wb = (sb + J zb) / (2 gamma), gamma = sqrt((1 + sb.zb) / 2); q = J wb.
    c = 1.0 / (2.0 * (0.5 * (1.0 + t0 * u0 + t1 * u1 + t2 * u2 + t3 * u3)).sqrt());
    q0 = (t0 + u0) * c;
    q1 = (u1 - t1) * c;
    q2 = (u2 - t2) * c;
    q3 = (u3 - t3) * c;
    // v = (wb + e0) / sqrt(2 (wb0 + 1)), e0 = (1, 0, 0, 0).
    c = 1.0 / (2.0 * (q0 + 1.0)).sqrt();
    v0 = (q0 + 1.0) * c;
    v1 = -q1 * c;
    v2 = -q2 * c;
    v3 = -q3 * c;
    // lambda = W z = beta (2 (v.z) v - J z).
    c = 2.0 * (v0 * z0 + v1 * z1 + v2 * z2 + v3 * z3);
    l0 = beta * (c * v0 - z0);
    l1 = beta * (c * v1 + z1);
    l2 = beta * (c * v2 + z2);
    l3 = beta * (c * v3 + z3);

    // Newton matrix: d2f + sum_i G_i^T W_i^-2 G_i, W^-2 = beta^-2 (2 q q^T - J). The rank-one
    // parts form gq^T gq; the -J parts contribute -(a.dd)^2 + ||dC a||^2 with weights beta^-2,
    // i.e. -S in the d block and tr(dC S dC) in the C block for S = sum_i beta_i^-2 a_i a_i^T.
    wt = 1.0 / (beta * beta);
    c = std::sqrt(2.0) / beta;
    gq.col(0) = (-(q1 * a0) * c).matrix();
    gq.col(1) = (-(q2 * a1) * c).matrix();
    gq.col(2) = (-(q3 * a2) * c).matrix();
    gq.col(3) = (-(q1 * a1 + q2 * a0) * c).matrix();
    gq.col(4) = (-(q1 * a2 + q3 * a0) * c).matrix();
    gq.col(5) = (-(q2 * a2 + q3 * a1) * c).matrix();
    gq.col(6) = (q0 * a0 * c).matrix();
    gq.col(7) = (q0 * a1 * c).matrix();
    gq.col(8) = (q0 * a2 * c).matrix();
    H.noalias() += gq.transpose().lazyProduct(gq);
    Eigen::Matrix3d S;
    S(0, 0) = (wt * a0 * a0).sum();
    S(1, 1) = (wt * a1 * a1).sum();
    S(2, 2) = (wt * a2 * a2).sum();
    S(0, 1) = S(1, 0) = (wt * a0 * a1).sum();
    S(0, 2) = S(2, 0) = (wt * a0 * a2).sum();
    S(1, 2) = S(2, 1) = (wt * a1 * a2).sum();
    AddTraceForm(S, &H);
    H.bottomRightCorner<3, 3>() -= S;
    Eigen::LLT<Mat9> newton(H);
    if (newton.info() != Eigen::Success) {
      result.status = MvieStatus::kNumericalFailure;
      break;
    }

    // Predictor (affine scaling): r_c = -lambda, right-hand side -grad f,
    // dz_a = -z - W^-2 ds_a.
    const Vec9 dxa = newton.solve(-grad);
    set_ds(dxa);
    c = 2.0 * (q0 * ds0 + q1 * ds1 + q2 * ds2 + q3 * ds3);
    dz0 = -z0 - wt * (c * q0 - ds0);
    dz1 = -z1 - wt * (c * q1 + ds1);
    dz2 = -z2 - wt * (c * q2 + ds2);
    dz3 = -z3 - wt * (c * q3 + ds3);
    // (Positive definiteness of C is not part of this step bound; the step below backtracks.)
    const double alpha_a =
        std::min({1.0, MaxConeStep(f, F::kS0, F::kDs0), MaxConeStep(f, F::kZ0, F::kDz0)});
    const double mu_aff = ((s0 + alpha_a * ds0) * (z0 + alpha_a * dz0) +
                           (s1 + alpha_a * ds1) * (z1 + alpha_a * dz1) +
                           (s2 + alpha_a * ds2) * (z2 + alpha_a * dz2) +
                           (s3 + alpha_a * ds3) * (z3 + alpha_a * dz3))
                              .sum() /
                          m;
    const double sigma = std::clamp(std::pow(std::max(mu_aff, 0.0) / mu, 3), 0.0, 1.0);

    // Corrector: r_c = lambda \ (sigma mu e - lambda o lambda - (W^-1 ds_a) o (W dz_a)), and
    // t = W^-1 r_c. W^-1 y = (2 (Jv.y) Jv - J y) / beta, W y = beta (2 (v.y) v - J y).
    // p = W^-1 ds_a into t, r = W dz_a into u.
    c = 2.0 * (v0 * ds0 - v1 * ds1 - v2 * ds2 - v3 * ds3);
    t0 = (c * v0 - ds0) / beta;
    t1 = (-c * v1 + ds1) / beta;
    t2 = (-c * v2 + ds2) / beta;
    t3 = (-c * v3 + ds3) / beta;
    c = 2.0 * (v0 * dz0 + v1 * dz1 + v2 * dz2 + v3 * dz3);
    u0 = beta * (c * v0 - dz0);
    u1 = beta * (c * v1 + dz1);
    u2 = beta * (c * v2 + dz2);
    u3 = beta * (c * v3 + dz3);
    // w = sigma mu e0 - lambda o lambda - p o r into ds (Jordan product x o y = (x.y,
    // x0 y1 + y0 x1)); ds_a is not needed any more.
    ds0 = sigma * mu - (l0 * l0 + l1 * l1 + l2 * l2 + l3 * l3) -
          (t0 * u0 + t1 * u1 + t2 * u2 + t3 * u3);
    ds1 = -2.0 * l0 * l1 - (t0 * u1 + u0 * t1);
    ds2 = -2.0 * l0 * l2 - (t0 * u2 + u0 * t2);
    ds3 = -2.0 * l0 * l3 - (t0 * u3 + u0 * t3);
    // r_c = lambda \ w into u: rc0 = (l0 w0 - l1.w1) / det(lambda), rc1 = (w1 - rc0 l1) / l0.
    c = (l1 * l1 + l2 * l2 + l3 * l3).sqrt();
    u0 = (l0 * ds0 - l1 * ds1 - l2 * ds2 - l3 * ds3) / ((l0 - c) * (l0 + c));
    u1 = (ds1 - u0 * l1) / l0;
    u2 = (ds2 - u0 * l2) / l0;
    u3 = (ds3 - u0 * l3) / l0;
    // t = W^-1 r_c.
    c = 2.0 * (v0 * u0 - v1 * u1 - v2 * u2 - v3 * u3);
    t0 = (c * v0 - u0) / beta;
    t1 = (-c * v1 + u1) / beta;
    t2 = (-c * v2 + u2) / beta;
    t3 = (-c * v3 + u3) / beta;
    const Vec9 dx = newton.solve(-rx - sum_gt(t0, t1, t2, t3));
    if (!dx.allFinite()) {
      result.status = MvieStatus::kNumericalFailure;
      break;
    }
    // ds = -G dx, dz = t - W^-2 ds.
    set_ds(dx);
    c = 2.0 * (q0 * ds0 + q1 * ds1 + q2 * ds2 + q3 * ds3);
    dz0 = t0 - wt * (c * q0 - ds0);
    dz1 = t1 - wt * (c * q1 + ds1);
    dz2 = t2 - wt * (c * q2 + ds2);
    dz3 = t3 - wt * (c * q3 + ds3);
    double alpha = std::min(
        1.0, options.step_fraction *
                 std::min(MaxConeStep(f, F::kS0, F::kDs0), MaxConeStep(f, F::kZ0, F::kDz0)));
    // Take the step, then check strict feasibility exactly (round-off could put a cone on its
    // boundary, and C must stay positive definite); halve the step until all of it holds.
    bool ok = false;
    for (int tries = 0; tries < 30 && !ok; ++tries, alpha *= 0.5) {
      const Vec9 xn = x + alpha * dx;
      if (!IsPositiveDefinite(xn)) continue;
      u0 = z0 + alpha * dz0;
      u1 = z1 + alpha * dz1;
      u2 = z2 + alpha * dz2;
      u3 = z3 + alpha * dz3;
      if (!all_in_cone(u0, u1, u2, u3)) continue;
      set_slack(xn);
      if (!all_in_cone(s0, s1, s2, s3)) {
        set_slack(x);
        continue;
      }
      ok = true;
      x = xn;
      z0 = u0;
      z1 = u1;
      z2 = u2;
      z3 = u3;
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
