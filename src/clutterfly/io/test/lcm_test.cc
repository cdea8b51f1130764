#include "clutterfly/io/lcm_messages.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include "clutterfly/io/atomic_file.h"
#include "clutterfly/testing/test_utils.h"
#include "random_trajectory.h"

namespace clutterfly::io {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using clutterfly::testing::TempDirectory;
using testing::RandomTrajectory;
using trajectory::PiecewisePolynomial;

TEST(LcmTest, TrajectoryMessageEncodesAndDecodes) {
  const PiecewisePolynomial traj = RandomTrajectory(5, 5, 4, 31);
  const auto message = ToLcmTrajectory(traj, {0, 2, 2, 1, 3}, true, 1234567);
  const std::string bytes = EncodeLcm(message);
  EXPECT_EQ(static_cast<int>(bytes.size()), message.getEncodedSize());
  const auto decoded = DecodeLcm<clutterfly_lcm::trajectory_t>(bytes, "test");
  EXPECT_EQ(decoded.utime, 1234567);
  EXPECT_EQ(decoded.frame, "world");
  EXPECT_EQ(decoded.num_pieces, 5);
  EXPECT_EQ(decoded.num_coefficients, 6);
  EXPECT_THAT(decoded.regions, ElementsAre(0, 2, 2, 1, 3));
  EXPECT_TRUE(decoded.certified);
  EXPECT_EQ(decoded.durations, traj.durations());
  const PiecewisePolynomial back = FromLcmTrajectory(decoded);
  for (int i = 0; i <= 300; ++i) {
    const double t = traj.total_duration() * i / 300.0;
    EXPECT_LT((back.Evaluate(t) - traj.Evaluate(t)).cwiseAbs().maxCoeff(), 1e-9);
  }
  // Monomial layout: coefficient k of output c is tau^k's (checked against the trajectory).
  const Eigen::MatrixXd m = traj.MonomialCoefficients(2);
  EXPECT_EQ(decoded.coefficients[2][1][3], m(3, 1));
}

TEST(LcmTest, ThreeOutputTrajectoryGetsZeroYawAndUnknownRegions) {
  const auto message = ToLcmTrajectory(RandomTrajectory(2, 3, 3, 32), {}, false, 0);
  EXPECT_THAT(message.regions, ElementsAre(-1, -1));
  for (double c : message.coefficients[1][3]) EXPECT_EQ(c, 0.0);
  EXPECT_THROW(ToLcmTrajectory(RandomTrajectory(2, 3, 3, 32), {1}, false, 0), std::invalid_argument);
  EXPECT_THROW(ToLcmTrajectory(PiecewisePolynomial(), {}, false, 0), std::invalid_argument);
}

TEST(LcmTest, MalformedTrajectoryMessagesAreRejected) {
  auto message = ToLcmTrajectory(RandomTrajectory(2, 3, 4, 33), {}, false, 0);
  message.durations[1] = -1.0;
  try {
    (void)FromLcmTrajectory(message);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("piece 1 duration"));
  }
  message = ToLcmTrajectory(RandomTrajectory(2, 3, 4, 33), {}, false, 0);
  message.num_pieces = 0;
  EXPECT_THROW((void)FromLcmTrajectory(message), std::invalid_argument);
}

// Overwrites the big-endian int32 at `at`.
void PutInt32(std::string* bytes, size_t at, uint32_t value) {
  for (int k = 0; k < 4; ++k) (*bytes)[at + k] = static_cast<char>(value >> (24 - 8 * k));
}

std::string DecodeMessage(const std::string& bytes) {
  try {
    (void)DecodeLcm<clutterfly_lcm::trajectory_t>(bytes, "t.lcm");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "decoded";
}

TEST(LcmTest, LengthFieldsAreCheckedBeforeTheyAllocate) {
  const std::string good = EncodeLcm(ToLcmTrajectory(RandomTrajectory(2, 7, 4, 34), {}, false, 5));
  // Layout: hash 0-7, utime 8-15, frame length 16-19 ("world" and its zero: 6), frame 20-25,
  // num_pieces 26-29, num_coefficients 30-33.
  ASSERT_EQ(DecodeMessage(good), "decoded");
  std::string bytes = good;
  PutInt32(&bytes, 26, 0x7fffffff);  // 16 GiB of durations from a 571-byte message
  const std::string prefix =
      "t.lcm: " + std::to_string(good.size()) + " bytes do not decode as trajectory_t";
  EXPECT_THAT(DecodeMessage(bytes),
              HasSubstr(prefix + ": num_pieces 2147483647 with num_coefficients 8 need"));
  bytes = good;
  PutInt32(&bytes, 30, 0x7fffffff);
  EXPECT_THAT(DecodeMessage(bytes), HasSubstr("num_coefficients 2147483647 need"));
  bytes = good;
  PutInt32(&bytes, 26, 0xffffffff);
  EXPECT_THAT(DecodeMessage(bytes),
              HasSubstr("num_pieces -1, num_coefficients 8, expected both >= 0"));
  bytes = good;
  PutInt32(&bytes, 30, 0x80000000);
  EXPECT_THAT(DecodeMessage(bytes), HasSubstr("expected both >= 0"));
  for (uint32_t length : {0u, 0xffffffffu, 0x80000000u}) {
    bytes = good;
    PutInt32(&bytes, 16, length);
    EXPECT_THAT(DecodeMessage(bytes), HasSubstr("frame length")) << length;
  }
  bytes = good;
  PutInt32(&bytes, 16, 0x7fffffff);  // longer than the message: lcm-gen's own check
  EXPECT_EQ(DecodeMessage(bytes), prefix);
  // One more piece than the bytes hold, and every truncation.
  bytes = good;
  PutInt32(&bytes, 26, 3);
  EXPECT_THAT(DecodeMessage(bytes),
              HasSubstr("num_pieces 3 with num_coefficients 8 need 268 bytes per piece"));
  for (size_t n = 0; n < good.size(); ++n) {
    EXPECT_THAT(DecodeMessage(good.substr(0, n)),
                HasSubstr("t.lcm: " + std::to_string(n) + " bytes do not decode"));
  }
}

TEST(LcmTest, StateCommandAndPoseEncodeAndDecode) {
  clutterfly_lcm::vehicle_state_t state{};
  state.utime = 42;
  for (int i = 0; i < 3; ++i) {
    state.position[i] = 0.1 * i;
    state.velocity[i] = -0.2 * i;
    state.rpy[i] = 0.01 * i;
    state.angular_velocity[i] = 3.0 + i;
  }
  const auto s = DecodeLcm<clutterfly_lcm::vehicle_state_t>(EncodeLcm(state), "state");
  EXPECT_EQ(s.utime, 42);
  EXPECT_EQ(s.position[2], 0.2);
  EXPECT_EQ(s.velocity[1], -0.2);
  EXPECT_EQ(s.angular_velocity[2], 5.0);

  clutterfly_lcm::attitude_command_t command{};
  command.utime = 7;
  command.rpy_des[0] = 0.3;
  command.angular_velocity_des[2] = -1.5;
  command.omega0_squared_des = 4.2e6;
  const auto c = DecodeLcm<clutterfly_lcm::attitude_command_t>(EncodeLcm(command), "command");
  EXPECT_EQ(c.rpy_des[0], 0.3);
  EXPECT_EQ(c.angular_velocity_des[2], -1.5);
  EXPECT_EQ(c.omega0_squared_des, 4.2e6);

  clutterfly_lcm::mocap_pose_t pose{};
  pose.quaternion[0] = 1.0;
  pose.valid = true;
  const auto p = DecodeLcm<clutterfly_lcm::mocap_pose_t>(EncodeLcm(pose), "pose");
  EXPECT_EQ(p.quaternion[0], 1.0);
  EXPECT_TRUE(p.valid);
}

TEST(LcmTest, DecodingTheWrongTypeFails) {
  clutterfly_lcm::vehicle_state_t state{};
  try {
    (void)DecodeLcm<clutterfly_lcm::attitude_command_t>(EncodeLcm(state), "CLUTTERFLY_STATE");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("CLUTTERFLY_STATE"));
    EXPECT_THAT(e.what(), HasSubstr("attitude_command_t"));
  }
}

TEST(LcmTest, LogWrittenHereReadsBackWithLcmsOwnReader) {
  TempDirectory dir;
  const std::string path = dir.File("flight.lcmlog");
  std::vector<LcmLogEvent> events;
  events.push_back({1000, kLcmTrajectoryChannel,
                    EncodeLcm(ToLcmTrajectory(RandomTrajectory(3, 5, 4, 34), {}, true, 1000))});
  for (int k = 0; k < 50; ++k) {
    clutterfly_lcm::vehicle_state_t state{};
    state.utime = 1000 + 8333 * k;
    state.position[0] = 0.01 * k;
    events.push_back({state.utime, kLcmStateChannel, EncodeLcm(state)});
  }
  WriteLcmLog(path, events);
  EXPECT_THAT(dir.Entries(), ElementsAre("flight.lcmlog"));

  // LCM's reader, used directly.
  lcm::LogFile log(path, "r");
  ASSERT_TRUE(log.good());
  int count = 0;
  int64_t last = -1;
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    EXPECT_GE(e->timestamp, last);
    last = e->timestamp;
    if (e->channel == kLcmStateChannel) {
      clutterfly_lcm::vehicle_state_t s;
      ASSERT_GE(s.decode(e->data, 0, e->datalen), 0);
      EXPECT_EQ(s.utime, e->timestamp);
      EXPECT_DOUBLE_EQ(s.position[0], 0.01 * (count - 1));
    } else {
      EXPECT_EQ(e->channel, kLcmTrajectoryChannel);
      clutterfly_lcm::trajectory_t t;
      ASSERT_GE(t.decode(e->data, 0, e->datalen), 0);
      EXPECT_EQ(t.num_pieces, 3);
    }
    ++count;
  }
  EXPECT_EQ(count, 51);
  // And the module's wrapper agrees.
  const auto back = ReadLcmLog(path);
  ASSERT_EQ(back.size(), events.size());
  for (size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].utime, events[i].utime);
    EXPECT_EQ(back[i].channel, events[i].channel);
    EXPECT_EQ(back[i].data, events[i].data);
  }
}

TEST(LcmTest, BadLogEventsWriteNothing) {
  TempDirectory dir;
  std::vector<LcmLogEvent> events = {{10, "A", "x"}, {5, "A", "y"}};
  try {
    WriteLcmLog(dir.File("bad.lcmlog"), events);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("expected non-decreasing times"));
  }
  events = {{10, "", "x"}};
  EXPECT_THROW(WriteLcmLog(dir.File("bad.lcmlog"), events), std::invalid_argument);
  EXPECT_TRUE(dir.Entries().empty());
  EXPECT_THROW((void)ReadLcmLog(dir.File("missing.lcmlog")), FileError);
}

}  // namespace
}  // namespace clutterfly::io
