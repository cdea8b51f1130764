#pragma once
/** @file
Helpers shared by the GoogleTest suites (the way Pinocchio's unittest/utils serves its tests):
one copy of what several test files need, linked into every test by clutterfly_add_test() as
clutterfly::testing. Module-specific fixtures stay beside their tests (for example
regions/test/test_scenes.h). The Crazyflie loader is in crazyflie.h, which needs clutterfly::model. */

#include <exception>
#include <random>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <gtest/gtest.h>

namespace clutterfly::testing {

/** The what() of the `Exception` that `f()` throws, or "(no exception)" if it returns; an exception
of another type propagates (and fails the test). */
template <typename Exception = std::exception, typename F>
std::string ThrowMessage(F&& f) {
  try {
    f();
  } catch (const Exception& e) {
    return e.what();
  }
  return "(no exception)";
}

/** Adds a test failure unless `f()` throws std::invalid_argument whose message contains `text`. */
template <typename F>
void ExpectThrowsWith(F&& f, const std::string& text) {
  try {
    f();
    ADD_FAILURE() << "expected std::invalid_argument containing '" << text << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

/** A `rows` x `cols` matrix of independent N(0, scale^2) draws from `rng`, filled row by row. */
inline Eigen::MatrixXd RandomMatrix(std::mt19937& rng, int rows, int cols, double scale = 1.0) {
  std::normal_distribution<double> normal(0.0, scale);
  Eigen::MatrixXd M(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) M(i, j) = normal(rng);
  }
  return M;
}

/** Value at s of the polynomial with monomial coefficients c (ascending powers), by Horner's
rule: an independent evaluation to check Bernstein arithmetic against. */
inline double Horner(const Eigen::VectorXd& c, double s) {
  double v = 0.0;
  for (int k = static_cast<int>(c.size()) - 1; k >= 0; --k) v = v * s + c(k);
  return v;
}

/** The 8 corners of the axis-aligned box [lo, hi] as columns; corner i takes hi on axis k
exactly when bit k of i is set. */
inline Eigen::Matrix3Xd BoxPoints(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Eigen::Matrix3Xd p(3, 8);
  for (int i = 0; i < 8; ++i) {
    p.col(i) << ((i & 1) ? hi.x() : lo.x()), ((i & 2) ? hi.y() : lo.y()), ((i & 4) ? hi.z() : lo.z());
  }
  return p;
}

/** A fresh, uniquely named folder under the system temp dir (mkdtemp), removed with everything in
it on destruction. @throws std::runtime_error if it cannot be created. */
class TempDirectory {
 public:
  /** `prefix` starts the folder's name (the rest is random). */
  explicit TempDirectory(std::string_view prefix = "clutterfly-test");
  ~TempDirectory();
  TempDirectory(const TempDirectory&) = delete;
  TempDirectory& operator=(const TempDirectory&) = delete;

  /** The folder's absolute path. */
  const std::string& path() const { return path_; }
  /** The path of `name` inside the folder (the file need not exist). */
  std::string File(const std::string& name) const { return path_ + "/" + name; }
  /** Names of the entries in the folder, sorted. */
  std::vector<std::string> Entries() const;

 private:
  std::string path_;
};

}  // namespace clutterfly::testing
