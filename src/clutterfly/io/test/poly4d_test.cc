#include "clutterfly/io/poly4d.h"

#include <cmath>
#include <cstring>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/io/atomic_file.h"
#include "clutterfly/io/monomial_pieces.h"
#include "clutterfly/testing/test_utils.h"
#include "random_trajectory.h"

namespace clutterfly::io {
namespace {

using ::testing::HasSubstr;
using clutterfly::testing::TempDirectory;
using testing::RandomTrajectory;
using trajectory::PiecewisePolynomial;

// Decodes float k of a piece by hand: little-endian bytes assembled explicitly.
float FloatAt(const std::string& bytes, size_t offset) {
  uint32_t bits = 0;
  for (int b = 0; b < 4; ++b) {
    bits |= static_cast<uint32_t>(static_cast<unsigned char>(bytes[offset + b])) << (8 * b);
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

TEST(Poly4dTest, LayoutIsFloatCoefficientsThenDuration) {
  const PiecewisePolynomial traj = RandomTrajectory(3, 7, 4, 21);
  const std::string bytes = EncodePoly4d(traj);
  ASSERT_EQ(bytes.size(), 3u * 132u);
  for (int j = 0; j < 3; ++j) {
    const Eigen::MatrixXd m = traj.MonomialCoefficients(j);
    for (int output = 0; output < 4; ++output) {
      for (int k = 0; k < 8; ++k) {
        EXPECT_EQ(FloatAt(bytes, 132 * j + 4 * (8 * output + k)), static_cast<float>(m(k, output)))
            << "piece " << j << " output " << output << " power " << k;
      }
    }
    EXPECT_EQ(FloatAt(bytes, 132 * j + 128), static_cast<float>(traj.duration(j)));
  }
}

TEST(Poly4dTest, RoundTripsThroughAFile) {
  TempDirectory dir;
  const PiecewisePolynomial traj = RandomTrajectory(31, 5, 3, 22);  // the memory's limit
  WritePoly4d(dir.File("t.bin"), traj);
  EXPECT_EQ(ReadFile(dir.File("t.bin")).size(), 31u * 132u);
  const PiecewisePolynomial back = ReadPoly4d(dir.File("t.bin"));
  ASSERT_EQ(back.num_pieces(), 31);
  EXPECT_EQ(back.degree(), 7);
  // The decoded coefficients are the float32 roundings of the original ones (the trajectory
  // stores Bernstein points, so reading them back as monomials costs a few double ulps).
  for (int j = 0; j < 31; ++j) {
    const Eigen::MatrixXd original = traj.WithYaw().MonomialCoefficients(j);
    const Eigen::MatrixXd decoded = back.MonomialCoefficients(j);
    for (int c = 0; c < 4; ++c) {
      for (int k = 0; k < 8; ++k) {
        const double expected = k < original.rows() ? static_cast<float>(original(k, c)) : 0.0;
        EXPECT_NEAR(decoded(k, c), expected, 1e-9 * (1.0 + std::abs(expected)));
      }
    }
    EXPECT_EQ(back.duration(j), static_cast<float>(traj.duration(j)));
  }
  // float32 keeps 24 bits: on each piece the value moves by at most about 2^-24 times the sum of
  // |c_k| tau^k (plus the duration's rounding); 1e-6 of that sum bounds it with room to spare.
  for (int j = 0; j < traj.num_pieces(); ++j) {
    const Eigen::MatrixXd m = traj.WithYaw().MonomialCoefficients(j);
    double scale = 1.0;
    for (int k = 0; k < m.rows(); ++k) {
      scale += m.row(k).cwiseAbs().maxCoeff() * std::pow(traj.duration(j), k);
    }
    for (int i = 0; i <= 20; ++i) {
      const double s = i / 20.0;
      const Eigen::VectorXd a = back.EvaluatePiece(j, s);
      const Eigen::VectorXd b = traj.WithYaw().EvaluatePiece(j, s);
      EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-6 * scale) << "piece " << j << " s " << s;
    }
  }
}

TEST(Poly4dTest, RejectsMoreThanThirtyOnePiecesSuggestingSplit) {
  const PiecewisePolynomial traj = RandomTrajectory(32, 5, 4, 23);
  try {
    (void)EncodePoly4d(traj);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("32 pieces"));
    EXPECT_THAT(e.what(), HasSubstr("at most 31"));
    EXPECT_THAT(e.what(), HasSubstr("split"));
  }
  // Split as suggested: both halves fit.
  EXPECT_EQ(EncodePoly4d(SlicePieces(traj, 0, 16)).size(), 16u * 132u);
  EXPECT_EQ(EncodePoly4d(SlicePieces(traj, 16, 16)).size(), 16u * 132u);
  Poly4dOptions bigger;
  bigger.max_pieces = 64;
  EXPECT_EQ(EncodePoly4d(traj, bigger).size(), 32u * 132u);
  bigger.max_pieces = 0;
  EXPECT_THROW((void)EncodePoly4d(traj, bigger), std::invalid_argument);
}

TEST(Poly4dTest, RejectsHighDegreeAndOverflow) {
  try {
    (void)EncodePoly4d(RandomTrajectory(2, 9, 4, 24));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("poly4d: the trajectory has degree 9"));
  }
  // A huge coefficient does not fit a float32.
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(2, 3);
  P(1, 0) = 1e300;
  try {
    (void)EncodePoly4d(PiecewisePolynomial({1.0}, {P}));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("does not fit in a float32"));
  }
}

TEST(Poly4dTest, DecodeErrorsNameThePieceAndOffset) {
  const std::string good = EncodePoly4d(RandomTrajectory(2, 7, 4, 25));
  try {
    (void)DecodePoly4d(good.substr(0, 200), "short.bin");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("short.bin: 200 bytes, expected a positive multiple of 132"));
  }
  EXPECT_THROW((void)DecodePoly4d("", "empty.bin"), std::invalid_argument);
  std::string bad = good;
  const float zero = 0.0f;
  std::memcpy(bad.data() + 132 + 128, &zero, 4);  // +0.0f: all bytes zero in any byte order
  try {
    (void)DecodePoly4d(bad, "bad.bin");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("bad.bin: piece 1, byte 260: duration 0"));
  }
  bad = good;
  const uint32_t nan_bits = 0x7FC00000u;
  for (int b = 0; b < 4; ++b) bad[8 + b] = static_cast<char>((nan_bits >> (8 * b)) & 0xFF);
  try {
    (void)DecodePoly4d(bad, "nan.bin");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("nan.bin: piece 0, byte 8: coefficient is not finite"));
  }
}

}  // namespace
}  // namespace clutterfly::io
