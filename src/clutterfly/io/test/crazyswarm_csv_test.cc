#include "clutterfly/io/crazyswarm_csv.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/io/atomic_file.h"
#include "clutterfly/io/text_fields.h"
#include "clutterfly/io/trajectory_json.h"
#include "clutterfly/testing/test_utils.h"
#include "random_trajectory.h"

namespace clutterfly::io {
namespace {

using ::testing::HasSubstr;
using clutterfly::testing::TempDirectory;
using clutterfly::testing::ThrowMessage;
using testing::RandomTrajectory;
using trajectory::PiecewisePolynomial;

// A CSV loaded the way Crazyswarm's uav_trajectory.py does it (loadtxt(skiprows=1,
// usecols=range(33))), written here independently of the module's reader.
struct LoadedCsv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
};

LoadedCsv LoadLikeCrazyswarm(const std::string& text) {
  LoadedCsv out;
  std::istringstream in(text);
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (first) {
      out.header = cells;
      first = false;
      continue;
    }
    std::vector<double> row;
    for (int c = 0; c < 33; ++c) row.push_back(std::stod(cells.at(c)));
    out.rows.push_back(row);
  }
  return out;
}

// Position at global time t from the loaded rows: find the row, then Horner on tau.
Eigen::Vector4d EvaluateRows(const LoadedCsv& csv, double t) {
  size_t j = 0;
  double start = 0.0;
  while (j + 1 < csv.rows.size() && t >= start + csv.rows[j][0]) {
    start += csv.rows[j][0];
    ++j;
  }
  const double tau = t - start;
  Eigen::Vector4d out;
  for (int output = 0; output < 4; ++output) {
    double v = 0.0;
    for (int k = 7; k >= 0; --k) v = v * tau + csv.rows[j][1 + output * 8 + k];
    out[output] = v;
  }
  return out;
}

TEST(CrazyswarmCsvTest, HeaderHasTheThirtyThreeColumns) {
  const std::string header = CrazyswarmHeader();
  std::vector<std::string> names;
  std::stringstream ss(header);
  std::string cell;
  while (std::getline(ss, cell, ',')) names.push_back(cell);
  ASSERT_EQ(names.size(), 33u);
  EXPECT_EQ(names[0], "duration");
  EXPECT_EQ(names[1], "x^0");
  EXPECT_EQ(names[8], "x^7");
  EXPECT_EQ(names[9], "y^0");
  EXPECT_EQ(names[17], "z^0");
  EXPECT_EQ(names[25], "yaw^0");
  EXPECT_EQ(names[32], "yaw^7");
}

// The must-show check: the CSV, loaded with the documented column layout, evaluates to the same
// positions as the JSON trajectory at 1000 sample times.
TEST(CrazyswarmCsvTest, CsvMatchesJsonAtThousandSampleTimes) {
  TempDirectory dir;
  for (int degree : {3, 5, 7}) {
    const PiecewisePolynomial traj = RandomTrajectory(6, degree, 4, 100 + degree);
    TrajectoryRecord record;
    record.trajectory = traj;
    WriteTrajectoryJson(dir.File("t.json"), record);
    WriteCrazyswarmCsv(dir.File("t.csv"), traj);
    const PiecewisePolynomial from_json = ReadTrajectoryJson(dir.File("t.json")).trajectory;
    const LoadedCsv csv = LoadLikeCrazyswarm(ReadFile(dir.File("t.csv")));
    ASSERT_EQ(csv.rows.size(), 6u);
    double total = 0.0;
    for (const auto& row : csv.rows) total += row[0];
    EXPECT_NEAR(total, from_json.total_duration(), 1e-12);
    // Monomial coefficients in seconds lose a few digits to the basis change and the powers of
    // the duration; 1e-9 m is far below anything a Crazyflie resolves.
    constexpr double kTol = 1e-9;
    for (int i = 0; i < 1000; ++i) {
      const double t = from_json.total_duration() * i / 999.0;
      const Eigen::Vector4d csv_value = EvaluateRows(csv, t);
      const Eigen::VectorXd json_value = from_json.Evaluate(t);
      EXPECT_LT((csv_value - json_value).cwiseAbs().maxCoeff(), kTol)
          << "degree " << degree << " t " << t;
    }
    // And the module's own reader agrees.
    const PiecewisePolynomial back = ReadCrazyswarmCsv(dir.File("t.csv"));
    for (int i = 0; i < 100; ++i) {
      const double t = traj.total_duration() * i / 99.0;
      EXPECT_LT((back.Evaluate(t) - traj.Evaluate(t)).cwiseAbs().maxCoeff(), kTol);
    }
  }
}

TEST(CrazyswarmCsvTest, ThreeOutputsGetZeroYaw) {
  const PiecewisePolynomial traj = RandomTrajectory(3, 5, 3, 7);
  const LoadedCsv csv = LoadLikeCrazyswarm(FormatCrazyswarmCsv(traj));
  for (const auto& row : csv.rows) {
    for (int k = 0; k < 8; ++k) EXPECT_EQ(row[25 + k], 0.0);
  }
  EXPECT_NEAR((EvaluateRows(csv, 0.3).head<3>() - traj.Position(0.3)).norm(), 0.0, 1e-10);
}

TEST(CrazyswarmCsvTest, OnePieceIsSplitIntoTwoEqualHalves) {
  const PiecewisePolynomial traj = RandomTrajectory(1, 7, 4, 11);
  const LoadedCsv csv = LoadLikeCrazyswarm(FormatCrazyswarmCsv(traj));
  ASSERT_EQ(csv.rows.size(), 2u);
  EXPECT_EQ(csv.rows[0][0], 0.5 * traj.duration(0));
  EXPECT_EQ(csv.rows[1][0], 0.5 * traj.duration(0));
  for (int i = 0; i <= 200; ++i) {
    const double t = traj.total_duration() * i / 200.0;
    EXPECT_LT((EvaluateRows(csv, t) - traj.Evaluate(t)).cwiseAbs().maxCoeff(), 1e-10);
  }
}

TEST(CrazyswarmCsvTest, LowDegreeIsPaddedExactly) {
  // A cubic: x^4..x^7 must be exactly zero (elevation in the monomial basis is exact).
  const PiecewisePolynomial traj = RandomTrajectory(4, 3, 4, 5);
  const LoadedCsv csv = LoadLikeCrazyswarm(FormatCrazyswarmCsv(traj));
  for (size_t j = 0; j < csv.rows.size(); ++j) {
    const Eigen::MatrixXd m = traj.MonomialCoefficients(static_cast<int>(j));
    for (int output = 0; output < 4; ++output) {
      for (int k = 0; k < 8; ++k) {
        if (k > 3) {
          EXPECT_EQ(csv.rows[j][1 + 8 * output + k], 0.0);
        } else {
          EXPECT_EQ(csv.rows[j][1 + 8 * output + k], m(k, output));  // shortest round trip
        }
      }
    }
  }
}

TEST(CrazyswarmCsvTest, RejectsDegreeAboveSevenAndWrongOutputs) {
  try {
    (void)FormatCrazyswarmCsv(RandomTrajectory(2, 8, 4, 1));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("degree 8"));
    EXPECT_THAT(e.what(), HasSubstr("at most 8 coefficients"));
  }
  try {
    (void)FormatCrazyswarmCsv(RandomTrajectory(2, 5, 2, 1));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("2 outputs, expected 3"));
  }
  EXPECT_THROW((void)FormatCrazyswarmCsv(PiecewisePolynomial()), std::invalid_argument);
}

// The layout Crazyswarm itself ships (trailing comma after every field, 6-decimal numbers).
TEST(CrazyswarmCsvTest, ReadsTrailingCommaLayout) {
  std::string text = CrazyswarmHeader() + ",\n";
  for (int row = 0; row < 2; ++row) {
    text += row == 0 ? "1.050000," : "0.710000,";
    for (int c = 1; c < 33; ++c) text += (c == 1 + row ? "0.500000" : "-0.000000") + std::string(",");
    text += "\r\n";
  }
  const PiecewisePolynomial traj = ParseCrazyswarmCsv(text, "inline.csv");
  ASSERT_EQ(traj.num_pieces(), 2);
  EXPECT_EQ(traj.degree(), 7);
  EXPECT_EQ(traj.dim(), 4);
  EXPECT_DOUBLE_EQ(traj.duration(0), 1.05);
  EXPECT_NEAR(traj.MonomialCoefficients(0)(0, 0), 0.5, 1e-12);
  EXPECT_NEAR(traj.MonomialCoefficients(1)(1, 0), 0.5, 1e-12);
}

// The real Crazyswarm file from shared/ (the fresh-clone CI keeps shared/ beside the checkout).
TEST(CrazyswarmCsvTest, ReadsCrazyswarmFigure8) {
  const std::filesystem::path path =
      std::filesystem::path(CLUTTERFLY_SOURCE_DIR) / ".." / "shared" / "data" / "crazyswarm" /
      "figure8.csv";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  const PiecewisePolynomial traj = ReadCrazyswarmCsv(path.string());
  EXPECT_EQ(traj.num_pieces(), 10);
  EXPECT_EQ(traj.degree(), 7);
  // The figure eight is flown as one smooth curve: consecutive pieces join in position and
  // velocity to the 6 decimals the file is printed with.
  EXPECT_LT(traj.ContinuityError(1), 1e-4);
  // Row 1 begins at x^0 = 0 and row 2 at x^0 = 0.396058 (the file's numbers).
  EXPECT_NEAR(traj.Position(0.0).x(), 0.0, 1e-12);
  EXPECT_NEAR(traj.Position(1.05).x(), 0.396058, 1e-12);
  // Written back and read again: the same coefficients.
  const PiecewisePolynomial again = ParseCrazyswarmCsv(FormatCrazyswarmCsv(traj), "again.csv");
  for (int j = 0; j < traj.num_pieces(); ++j) {
    EXPECT_LT((again.MonomialCoefficients(j) - traj.MonomialCoefficients(j)).cwiseAbs().maxCoeff(),
              1e-12);
  }
}

TEST(CrazyswarmCsvTest, ParseErrorsNameFileLineAndField) {
  const std::string header = CrazyswarmHeader() + "\n";
  std::string row;
  for (int c = 0; c < 33; ++c) row += (c ? "," : "") + std::string(c == 0 ? "1" : "0");
  auto message = [](const std::string& text) {
    return ThrowMessage<std::invalid_argument>([&] { (void)ParseCrazyswarmCsv(text, "bad.csv"); });
  };
  EXPECT_THAT(message(""), HasSubstr("bad.csv: the file is empty"));
  EXPECT_THAT(message(row + "\n" + row + "\n"), HasSubstr("bad.csv line 1: expected a header line"));
  EXPECT_THAT(message(header), HasSubstr("bad.csv: no rows after the header line"));
  EXPECT_THAT(message(header + row + "\n1,2,3\n"),
              HasSubstr("bad.csv line 3: expected 33 numbers"));
  std::string bad_field = row;
  bad_field.replace(bad_field.find(",0", 10), 2, ",abc");
  EXPECT_THAT(message(header + bad_field + "\n"), HasSubstr("bad.csv line 2, field "));
  EXPECT_THAT(message(header + bad_field + "\n"), HasSubstr("'abc' is not a finite number"));
  std::string nan_field = row;
  nan_field.replace(nan_field.find(",0"), 2, ",nan");
  EXPECT_THAT(message(header + nan_field + "\n"), HasSubstr("field 2 (x^0): 'nan'"));
  std::string negative = row;
  negative[0] = '0';
  EXPECT_THAT(message(header + negative + "\n"),
              HasSubstr("line 2, field 1 (duration): 0 s, expected a positive duration"));
  // Blank lines and comments are skipped, extra columns ignored.
  EXPECT_EQ(ParseCrazyswarmCsv(header + "\n# note\n" + row + ",9,9\n", "ok.csv").num_pieces(), 1);
}

// A row: duration, then 32 coefficients, with `value` in column `column` (1-based) if given.
std::string Row(double duration, int column = 0, double value = 0.0) {
  std::string row = FormatDouble(duration);
  for (int c = 2; c <= 33; ++c) row += "," + (c == column ? FormatDouble(value) : std::string("0"));
  return row + "\n";
}

std::string ParseMessage(const std::string& text) {
  return ThrowMessage<std::invalid_argument>([&] { (void)ParseCrazyswarmCsv(text, "big.csv"); });
}

TEST(CrazyswarmCsvTest, RowsThatCannotWriteBackAreRejectedNamingLineAndField) {
  const std::string header = CrazyswarmHeader() + "\n";
  // 1e308 is a finite double, but its Bernstein form converts back to inf.
  EXPECT_THAT(ParseMessage(header + Row(1) + Row(1, 2, 1e308)),
              HasSubstr("big.csv line 3, field 2 (x^0): 1e+308 is too large to write back for a "
                        "1 s piece: |x^0| x duration^0 must be at most 4.1"));
  // The bound is on the coefficient times duration^k: yaw^7 of 1e292 over 10 s is 1e299.
  EXPECT_THAT(ParseMessage(header + Row(1) + Row(10, 33, 1e292)),
              HasSubstr("big.csv line 3, field 33 (yaw^7): 1e+292 is too large"));
  EXPECT_EQ(ParseMessage(header + Row(1) + Row(10, 33, 1e291)), "(no exception)");
  // Shorter pieces divide rounding errors by duration^k on the way back: a smaller bound
  // (4.2e298 x duration^7).
  EXPECT_EQ(ParseMessage(header + Row(1) + Row(1, 2, 1e20)), "(no exception)");
  EXPECT_THAT(ParseMessage(header + Row(1) + Row(1e-40, 2, 1e20)),
              HasSubstr("big.csv line 3, field 2 (x^0): 1e+20 is too large to write back for a "
                        "1e-40 s piece"));
  EXPECT_THAT(ParseMessage(header + Row(1) + Row(2e-43, 18, 1.0)),
              HasSubstr("big.csv line 3, field 18 (z^0): 1 is too large"));
  EXPECT_EQ(ParseMessage(header + Row(1) + Row(2e-43, 18, 0.5)), "(no exception)");
  // Durations whose seventh power is not a normal double.
  EXPECT_THAT(ParseMessage(header + Row(1e-50) + Row(1)),
              HasSubstr("big.csv line 2, field 1 (duration): 1e-50 s, expected a duration in "
                        "[1e-43, 1e+42] s"));
  EXPECT_THAT(ParseMessage(header + Row(1) + Row(1e50)),
              HasSubstr("line 3, field 1 (duration): 1e+50 s"));
  // A one-row file is written as two halves: half its duration must be long enough.
  EXPECT_EQ(ParseMessage(header + Row(1.5e-43) + Row(1)), "(no exception)");
  EXPECT_THAT(ParseMessage(header + Row(1.5e-43)),
              HasSubstr("[2e-43, 1e+42] s, so that the coefficients convert and write back (a "
                        "one-row file is written as two halves)"));
}

// The fuzz target's property as a test, on rows of extreme durations and magnitudes: an
// accepted file writes back to one that reads again with max(2, rows) pieces, twice over.
TEST(CrazyswarmCsvTest, AcceptedExtremeRowsWriteBack) {
  std::mt19937 rng(78);
  std::uniform_real_distribution<double> exponent(-320.0, 308.0);
  std::uniform_real_distribution<double> duration_exponent(-46.0, 44.0);
  int accepted = 0;
  int rejected = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int rows = 1 + trial % 3;
    std::string text = CrazyswarmHeader() + "\n";
    for (int r = 0; r < rows; ++r) {
      const double duration = std::pow(10.0, duration_exponent(rng));
      text += FormatDouble(duration);
      for (int c = 1; c < 33; ++c) {
        const double magnitude = std::pow(10.0, exponent(rng) / (1 + trial % 5));
        const double v = rng() % 4 == 0 ? 0.0 : (rng() % 2 ? 1 : -1) * magnitude;
        text += "," + FormatDouble(v);
      }
      text += "\n";
    }
    PiecewisePolynomial first;
    try {
      first = ParseCrazyswarmCsv(text, "extreme.csv");
    } catch (const std::invalid_argument&) {
      ++rejected;
      continue;
    }
    ++accepted;
    PiecewisePolynomial second;
    ASSERT_NO_THROW(second = ParseCrazyswarmCsv(FormatCrazyswarmCsv(first), "w1.csv")) << text;
    EXPECT_EQ(second.num_pieces(), std::max(2, rows));
    ASSERT_NO_THROW((void)ParseCrazyswarmCsv(FormatCrazyswarmCsv(second), "w2.csv")) << text;
  }
  EXPECT_GT(accepted, 30);
  EXPECT_GT(rejected, 30);
}

// Rows at 0.99 of the bound in every column (the largest rounding errors the bound allows) write
// back and read again, for one and for two rows.
TEST(CrazyswarmCsvTest, RowsJustInsideTheBoundWriteBack) {
  const double largest = std::numeric_limits<double>::max() / 4294967296.0;
  for (double duration : {1e-43 * 2.5, 1e-3, 0.5, 1.0, 3.0, 1e40}) {
    for (int rows : {1, 2}) {
      const double written = rows == 1 ? duration / 2 : duration;
      const double shrink = std::pow(std::min(1.0, written), 7) * (rows == 1 ? 0.5 : 1.0);
      std::string text = CrazyswarmHeader() + "\n";
      for (int r = 0; r < rows; ++r) {
        text += FormatDouble(duration);
        for (int c = 1; c < 33; ++c) {
          const int power = (c - 1) % 8;
          const double sign = (c + r) % 3 == 0 ? -1.0 : 1.0;
          text += "," + FormatDouble(sign * 0.99 * largest * shrink / std::pow(duration, power));
        }
        text += "\n";
      }
      PiecewisePolynomial first;
      ASSERT_NO_THROW(first = ParseCrazyswarmCsv(text, "edge.csv")) << duration << " " << rows;
      PiecewisePolynomial second;
      ASSERT_NO_THROW(second = ParseCrazyswarmCsv(FormatCrazyswarmCsv(first), "w1.csv"))
          << duration << " " << rows;
      ASSERT_NO_THROW((void)ParseCrazyswarmCsv(FormatCrazyswarmCsv(second), "w2.csv"))
          << duration << " " << rows;
    }
  }
}

TEST(CrazyswarmCsvTest, MissingFileIsAFileError) {
  EXPECT_THROW((void)ReadCrazyswarmCsv("/nonexistent/t.csv"), FileError);
}

}  // namespace
}  // namespace clutterfly::io
