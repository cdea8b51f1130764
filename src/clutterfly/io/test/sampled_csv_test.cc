#include "clutterfly/io/sampled_csv.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/testing/test_utils.h"
#include "random_trajectory.h"

namespace clutterfly::io {
namespace {

using ::testing::HasSubstr;
using clutterfly::testing::TempDirectory;
using clutterfly::testing::ThrowMessage;
using testing::RandomTrajectory;

TEST(SampledCsvTest, RoundTripsExactly) {
  TempDirectory dir;
  TimeSeries s;
  s.columns = {"t [s]", "x [m]", "u"};
  s.values.resize(4, 3);
  s.values << 0, 0.1, 1e-300, 0.01, 1.0 / 3.0, -2, 0.02, 5e8, 0, 0.03, -0.0, 7;
  WriteTimeSeriesCsv(dir.File("s.csv"), s);
  const TimeSeries back = ReadTimeSeriesCsv(dir.File("s.csv"));
  EXPECT_EQ(back.columns, s.columns);
  EXPECT_EQ(back.values, s.values);  // shortest round-trip text: bit-exact
  EXPECT_EQ(back.Column("x [m]"), 1);
  try {
    (void)back.Column("y [m]");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("no column 'y [m]', columns are: t [s], x [m], u"));
  }
}

TEST(SampledCsvTest, FlatOutputsMatchFiniteDifferences) {
  const auto traj = RandomTrajectory(4, 7, 4, 41);
  const TimeSeries s = SampleFlatOutputs(traj, 1000.0);
  ASSERT_EQ(s.columns.size(), 17u);
  EXPECT_EQ(s.values(0, 0), 0.0);
  EXPECT_DOUBLE_EQ(s.values(s.num_samples() - 1, 0), traj.total_duration());
  // Velocity column against central differences of the position column, away from breakpoints
  // (second-order difference error ~ h^2 |x'''| / 6 with h = 1 ms).
  const int x = s.Column("x [m]");
  const int vx = s.Column("vx [m/s]");
  int checked = 0;
  for (int i = 1; i + 1 < s.num_samples(); ++i) {
    const double t = s.values(i, 0);
    if (traj.PieceAt(t - 1e-3) != traj.PieceAt(t + 1e-3)) continue;
    const double h = s.values(i + 1, 0) - s.values(i - 1, 0);
    const double fd = (s.values(i + 1, x) - s.values(i - 1, x)) / h;
    EXPECT_NEAR(s.values(i, vx), fd, 1e-2 * (1 + std::abs(fd)));
    ++checked;
  }
  EXPECT_GT(checked, 1000);
}

TEST(SampledCsvTest, SampleTimesEndAtTheDuration) {
  const auto t = SampleTimes(1.0, 3.0);
  ASSERT_EQ(t.size(), 4u);
  EXPECT_DOUBLE_EQ(t[3], 1.0);
  const auto u = SampleTimes(1.05, 10.0);
  EXPECT_DOUBLE_EQ(u.back(), 1.05);
  EXPECT_DOUBLE_EQ(u[u.size() - 2], 1.0);
  EXPECT_THROW((void)SampleTimes(1.0, 0.0), std::invalid_argument);
  EXPECT_THROW((void)SampleTimes(-1.0, 10.0), std::invalid_argument);
}

TEST(SampledCsvTest, ErrorsNameLineAndColumn) {
  auto message = [](const std::string& text) {
    return ThrowMessage<std::invalid_argument>([&] { (void)ParseTimeSeriesCsv(text, "s.csv"); });
  };
  EXPECT_THAT(message(""), HasSubstr("s.csv: no header line"));
  EXPECT_THAT(message("t,x\n0,1\n1\n"), HasSubstr("s.csv line 3: expected 2 numbers"));
  EXPECT_THAT(message("t,x\n0,zz\n"), HasSubstr("s.csv line 2, column 2 (x): 'zz'"));
  TimeSeries bad;
  bad.columns = {"a,b"};
  bad.values = Eigen::MatrixXd::Zero(1, 1);
  EXPECT_THROW((void)FormatTimeSeriesCsv(bad), std::invalid_argument);
  bad.columns = {"a", "b"};
  EXPECT_THROW((void)FormatTimeSeriesCsv(bad), std::invalid_argument);
  bad.columns = {"a"};
  bad.values(0, 0) = std::numeric_limits<double>::quiet_NaN();
  try {
    (void)FormatTimeSeriesCsv(bad);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("sample 0, column 'a' is nan"));
  }
}

}  // namespace
}  // namespace clutterfly::io
