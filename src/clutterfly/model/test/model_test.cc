#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/model/motor.h"
#include "clutterfly/model/rigid_body.h"
#include "clutterfly/model/rotation.h"
#include "clutterfly/model/vehicle.h"
#include "clutterfly/model/vehicle_yaml.h"
#include "clutterfly/testing/crazyflie.h"
#include "clutterfly/testing/test_utils.h"

namespace clutterfly::model {
namespace {

using ::testing::HasSubstr;
using clutterfly::testing::kCrazyflieYaml;
using clutterfly::testing::ThrowMessage;

TEST(VehicleYaml, ReferenceFileMatchesDefaults) {
  const VehicleParameters file = LoadVehicle(kCrazyflieYaml);
  const VehicleParameters def;
  EXPECT_EQ(file.name, def.name);
  EXPECT_DOUBLE_EQ(file.mass, def.mass);
  EXPECT_TRUE(file.inertia.isApprox(def.inertia, 0.0));
  EXPECT_DOUBLE_EQ(file.arm_length, def.arm_length);
  EXPECT_DOUBLE_EQ(file.rotor.kf, def.rotor.kf);
  EXPECT_DOUBLE_EQ(file.rotor.km, def.rotor.km);
  EXPECT_DOUBLE_EQ(file.rotor.min_squared_speed, def.rotor.min_squared_speed);
  EXPECT_DOUBLE_EQ(file.rotor.max_squared_speed, def.rotor.max_squared_speed);
  EXPECT_DOUBLE_EQ(file.rotor.time_constant, def.rotor.time_constant);
  EXPECT_DOUBLE_EQ(file.duty_map.alpha, def.duty_map.alpha);
  EXPECT_DOUBLE_EQ(file.duty_map.beta, def.duty_map.beta);
  EXPECT_DOUBLE_EQ(file.duty_map.nominal_voltage, def.duty_map.nominal_voltage);
  EXPECT_DOUBLE_EQ(file.battery.internal_resistance, def.battery.internal_resistance);
  EXPECT_DOUBLE_EQ(file.battery.max_current_per_motor, def.battery.max_current_per_motor);
  EXPECT_DOUBLE_EQ(file.attitude.kp_roll_pitch, def.attitude.kp_roll_pitch);
  EXPECT_DOUBLE_EQ(file.attitude.kd_roll_pitch, def.attitude.kd_roll_pitch);
  EXPECT_DOUBLE_EQ(file.attitude.kp_yaw, def.attitude.kp_yaw);
  EXPECT_DOUBLE_EQ(file.attitude.kd_yaw, def.attitude.kd_yaw);
  // Paper-level facts: 34 g hovers near w^2 = 16.6 u^2; thrust over weight about 2.46 at 4.2 V.
  EXPECT_NEAR(HoverSquaredSpeed(file), 16.60, 0.01);
  EXPECT_NEAR(ThrustToWeight(file), 2.46, 0.01);
  EXPECT_NO_THROW(ValidateVehicle(file));
}

TEST(VehicleYaml, RoundTripsAtFullPrecision) {
  VehicleParameters p;
  p.name = "heavier";
  p.mass = 0.0371234567891234;
  p.inertia(0, 1) = p.inertia(1, 0) = 1.234567e-7;
  p.linear_drag = 0.0123;
  p.rotor.time_constant = 0.0271;
  const VehicleParameters q = ParseVehicle(VehicleToYaml(p));
  EXPECT_EQ(q.name, p.name);
  EXPECT_EQ(q.mass, p.mass);
  EXPECT_EQ(q.inertia, p.inertia);
  EXPECT_EQ(q.linear_drag, p.linear_drag);
  EXPECT_EQ(q.rotor.time_constant, p.rotor.time_constant);
}

TEST(VehicleYaml, ErrorsNameFileLineAndKey) {
  const std::string good = VehicleToYaml(VehicleParameters{});
  // Missing key.
  std::string text = good;
  text.replace(text.find("mass_kg"), 7, "mass_kX");
  std::string msg = ThrowMessage([&] { ParseVehicle(text, "v.yaml"); });
  EXPECT_THAT(msg, HasSubstr("v.yaml"));
  EXPECT_THAT(msg, HasSubstr("missing required key mass_kg"));
  // Unknown key with its line (mass is on line 2).
  EXPECT_THAT(msg, HasSubstr("v.yaml:"));
  msg = ThrowMessage([&] { ParseVehicle(good + "extra_key: 3\n", "v.yaml"); });
  EXPECT_THAT(msg, HasSubstr("unknown key extra_key"));
  const int lines = static_cast<int>(std::count(good.begin(), good.end(), '\n'));
  EXPECT_THAT(msg, HasSubstr("v.yaml:" + std::to_string(lines + 1)));
  // Misspelt nested key: the required one is reported missing.
  text = good;
  text.replace(text.find("  time_constant_s"), 17, "  time_constnt_s");
  msg = ThrowMessage([&] { ParseVehicle(text, "v.yaml"); });
  EXPECT_THAT(msg, HasSubstr("missing required key rotors.time_constant_s"));
  // Unknown nested key.
  text = good;
  text.replace(text.find("  time_constant_s"), 0, "  spin_direction: 1\n");
  msg = ThrowMessage([&] { ParseVehicle(text, "v.yaml"); });
  EXPECT_THAT(msg, HasSubstr("unknown key rotors.spin_direction"));
  // Not a number.
  text = good;
  text.replace(text.find("mass_kg: "), 9 + 5, "mass_kg: heavy");
  msg = ThrowMessage([&] { ParseVehicle(text, "v.yaml"); });
  EXPECT_THAT(msg, HasSubstr("mass_kg: expected a number"));
  EXPECT_THAT(msg, HasSubstr("v.yaml:2"));
  // Out of range.
  VehicleParameters bad;
  bad.rotor.max_squared_speed = 10.0;  // below hover
  msg = ThrowMessage([&] { ParseVehicle(VehicleToYaml(bad), "v.yaml"); });
  EXPECT_THAT(msg, HasSubstr("rotor.max_squared_speed = 10"));
  EXPECT_THAT(msg, HasSubstr("hover"));
  // Not YAML.
  msg = ThrowMessage([&] { ParseVehicle("mass_kg: [1, 2", "v.yaml"); });
  EXPECT_THAT(msg, HasSubstr("not valid YAML"));
  msg = ThrowMessage([&] { LoadVehicle("/nonexistent/vehicle.yaml"); });
  EXPECT_THAT(msg, HasSubstr("cannot open vehicle file '/nonexistent/vehicle.yaml'"));
  msg = ThrowMessage([&] { ParseVehicle("", "v.yaml"); });
  EXPECT_THAT(msg, HasSubstr("empty vehicle file"));
}

// UTF-8 bytes of one code point (written here apart from the module's decoder).
std::string Utf8(char32_t c) {
  std::string s;
  if (c < 0x80) {
    s += static_cast<char>(c);
  } else if (c < 0x800) {
    s += static_cast<char>(0xC0 | (c >> 6));
    s += static_cast<char>(0x80 | (c & 0x3F));
  } else if (c < 0x10000) {
    s += static_cast<char>(0xE0 | (c >> 12));
    s += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    s += static_cast<char>(0x80 | (c & 0x3F));
  } else {
    s += static_cast<char>(0xF0 | (c >> 18));
    s += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
    s += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    s += static_cast<char>(0x80 | (c & 0x3F));
  }
  return s;
}

TEST(VehicleYaml, NamesWithQuotesBackslashesAndControlsRoundTrip) {
  std::vector<std::string> names = {
      "cr\\zyflie", "\"quoted\"", "it's", "back\\\"slash", "line\nbreak", "cr\r\nlf", "tab\there",
      std::string("nul\0inside", 11), "", "null", "~", "true", "0.5", "- x: #y", "{a: b}", "[1]",
      "  leading", "trailing  ", "&anchor *alias !tag", "%YAML", "---", "...", "\x7f",
      "caf\u00e9", "\U0001F681 quadrotor"};
  std::string ascii;
  for (int c = 0; c < 128; ++c) ascii += static_cast<char>(c);
  names.push_back(ascii);
  // Code points a YAML reader may drop or alter when written raw, then a sample of the rest.
  for (char32_t c : {0x85, 0xA0, 0x2028, 0x2029, 0xFEFF, 0xFDD0, 0xFDEF, 0xFFFD, 0xFFFE, 0xFFFF,
                     0x1FFFE, 0x10FFFF, 0xE000}) {
    names.push_back("a" + Utf8(c) + "b");
  }
  for (char32_t c = 0x80; c <= 0x10FFFF; c += 1009) {
    if (c < 0xD800 || c > 0xDFFF) names.push_back(Utf8(c));
  }
  for (const std::string& name : names) {
    VehicleParameters p;
    p.name = name;
    const std::string text = VehicleToYaml(p);
    VehicleParameters back;
    ASSERT_NO_THROW(back = ParseVehicle(text, "name.yaml")) << text.substr(0, text.find('\n'));
    EXPECT_EQ(back.name, name) << text.substr(0, text.find('\n'));
    EXPECT_EQ(VehicleToYaml(back), text);
  }
}

TEST(VehicleYaml, NameThatIsNotUtf8IsRejected) {
  const std::string good = VehicleToYaml(VehicleParameters{});
  const size_t end = good.find('\n');
  // A stray byte, a truncated sequence, an overlong NUL, a surrogate, beyond U+10FFFF.
  for (const std::string bad :
       {"a\xff" "b", "ab\xc3", "\xc0\x80", "\xed\xa0\x80", "\xf4\x90\x80\x80"}) {
    const std::string text = "name: \"" + bad + "\"" + good.substr(end);
    const std::string msg = ThrowMessage([&] { ParseVehicle(text, "v.yaml"); });
    EXPECT_THAT(msg, HasSubstr("v.yaml:1: key name: expected UTF-8 text")) << bad;
    VehicleParameters p;
    p.name = bad;
    EXPECT_THAT(ThrowMessage([&] { (void)VehicleToYaml(p); }), HasSubstr("not UTF-8")) << bad;
  }
}

TEST(VehicleYaml, KeyThatIsASequenceIsRejected) {
  const std::string good = VehicleToYaml(VehicleParameters{});
  EXPECT_THAT(ThrowMessage([&] { ParseVehicle(good + "? [a, b]\n: 1\n", "v.yaml"); }),
              HasSubstr("v.yaml:"));
  EXPECT_THAT(ThrowMessage([&] { ParseVehicle(good + "? [a, b]\n: 1\n", "v.yaml"); }),
              HasSubstr("unknown key in the top level: a sequence or mapping used as a key"));
  std::string nested = good;
  nested.insert(nested.find("  time_constant_s"), "  ? {k: v}\n  : 2\n");
  EXPECT_THAT(ThrowMessage([&] { ParseVehicle(nested, "v.yaml"); }),
              HasSubstr("unknown key in rotors: a sequence or mapping used as a key"));
}

TEST(Vehicle, ValidationNamesFieldAndRange) {
  auto msg_for = [](auto mutate) {
    VehicleParameters p;
    mutate(p);
    return ThrowMessage([&] { ValidateVehicle(p); });
  };
  EXPECT_THAT(msg_for([](VehicleParameters& p) { p.mass = -1; }),
              HasSubstr("mass = -1: expected a finite value > 0"));
  EXPECT_THAT(msg_for([](VehicleParameters& p) { p.inertia(0, 1) = 1e-6; }),
              HasSubstr("symmetric"));
  EXPECT_THAT(msg_for([](VehicleParameters& p) { p.inertia(2, 2) = -1e-5; }),
              HasSubstr("positive definite"));
  EXPECT_THAT(msg_for([](VehicleParameters& p) { p.duty_map.alpha = 1.0; }),
              HasSubstr("duty_map.alpha = 1: expected a value in [0, 1)"));
  EXPECT_THAT(msg_for([](VehicleParameters& p) { p.rotor.min_squared_speed = 0.5; }),
              HasSubstr("rotor.min_squared_speed = 0.5"));
  EXPECT_THAT(msg_for([](VehicleParameters& p) { p.battery.empty_voltage = 5.0; }),
              HasSubstr("battery.empty_voltage = 5"));
  EXPECT_THAT(msg_for([](VehicleParameters& p) { p.battery.initial_charge = 0.0; }),
              HasSubstr("battery.initial_charge = 0: expected a value in (0, 1]"));
  EXPECT_THAT(msg_for([](VehicleParameters& p) { p.attitude.rate_hz = 0.0; }),
              HasSubstr("attitude_controller.rate_hz"));
  EXPECT_THAT(ThrowMessage([] { MaxSquaredSpeedAtVoltage(VehicleParameters{}, 0.0); }),
              HasSubstr("voltage = 0"));
}

TEST(Motor, DutyMapInvertsAndCompensatesVoltage) {
  const VehicleParameters p;
  constexpr double kTol = 1e-12;
  for (double w2 : {1.5, 5.0, 16.6, 30.0, 40.0}) {
    for (double v : {3.5, 3.9, 4.2}) {
      const double duty = DutyFromSquaredSpeed(p, w2, v);
      if (duty <= 1.0) {
        // Eq. (16) compensates the voltage: the same squared speed at any voltage.
        EXPECT_NEAR(SteadyStateSquaredSpeed(p, duty, v), w2, kTol * w2) << w2 << " " << v;
      } else {
        // Out of reach at this voltage: the motor saturates at full duty.
        EXPECT_LT(MaxSquaredSpeedAtVoltage(p, v), w2);
        EXPECT_NEAR(SteadyStateSquaredSpeed(p, duty, v), MaxSquaredSpeedAtVoltage(p, v), 1e-12);
      }
    }
  }
  // Full duty at nominal voltage is the rotor maximum; alpha gives beta; below alpha it stalls.
  EXPECT_NEAR(SteadyStateSquaredSpeed(p, 1.0, p.duty_map.nominal_voltage),
              p.rotor.max_squared_speed, 1e-12);
  EXPECT_NEAR(SteadyStateSquaredSpeed(p, p.duty_map.alpha, 3.7), p.duty_map.beta, 1e-12);
  EXPECT_EQ(SteadyStateSquaredSpeed(p, 0.5 * p.duty_map.alpha, 3.7), 0.0);
  EXPECT_NEAR(MaxSquaredSpeedAtVoltage(p, 4.2), p.rotor.max_squared_speed, 1e-12);
  EXPECT_NEAR(MaxSquaredSpeedAtVoltage(p, 3.7), SteadyStateSquaredSpeed(p, 1.0, 3.7), 1e-12);
}

TEST(Battery, SagsWithCurrentAndDrainsCharge) {
  const VehicleParameters p;
  Battery b(p);
  const double v_oc = p.battery.empty_voltage +
                      (p.battery.full_voltage - p.battery.empty_voltage) * p.battery.initial_charge;
  EXPECT_NEAR(b.OpenCircuitVoltage(), v_oc, 1e-12);
  EXPECT_NEAR(b.TerminalVoltage(2.0), v_oc - 2.0 * p.battery.internal_resistance, 1e-12);
  // 60 s at 2.5 A drains 150 C of 900 C.
  for (int i = 0; i < 60000; ++i) b.Step(2.5, 1e-3);
  EXPECT_NEAR(b.charge(), p.battery.initial_charge - 150.0 / (p.battery.capacity_mah * 3.6), 1e-9);
  // The measurement has settled on the terminal voltage.
  EXPECT_NEAR(b.measured_voltage(), b.TerminalVoltage(2.5), 1e-3);
  const RotorArray hover{16.6, 16.6, 16.6, 16.6};
  EXPECT_NEAR(MotorCurrent(p, hover), 4 * 1.4 * 16.6 / 40.87, 1e-12);
}

TEST(Rotation, MatchesAxisAngleCompositionAndInverts) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ang(-1.4, 1.4);
  for (int trial = 0; trial < 50; ++trial) {
    const double r = ang(rng), p = ang(rng), y = 2.0 * ang(rng);
    const Eigen::Matrix3d R = RotationFromRpy(r, p, y);
    const Eigen::Matrix3d ref = (Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX()))
                                    .toRotationMatrix();
    EXPECT_TRUE(R.isApprox(ref, 1e-14));
    const Eigen::Vector3d rpy = RpyFromRotation(R);
    EXPECT_NEAR(rpy(0), r, 1e-12);
    EXPECT_NEAR(rpy(1), p, 1e-12);
    EXPECT_NEAR(WrapAngle(rpy(2) - y), 0.0, 1e-12);
    // Euler rates <-> body rates: R' = R [w]x, checked by a central difference.
    const Eigen::Vector3d rates(ang(rng), ang(rng), ang(rng));
    constexpr double h = 1e-6;
    const Eigen::Matrix3d Rd = (RotationFromRpy(r + h * rates(0), p + h * rates(1), y + h * rates(2)) -
                                RotationFromRpy(r - h * rates(0), p - h * rates(1), y - h * rates(2))) /
                               (2 * h);
    const Eigen::Vector3d w = EulerRateToBodyRate(r, p) * rates;
    EXPECT_TRUE((R.transpose() * Rd).isApprox(Hat(w), 1e-7));
    EXPECT_TRUE(EulerRatesFromBodyRates<double>(r, p, w).isApprox(rates, 1e-12));
  }
  EXPECT_NEAR(WrapAngle(3 * std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(WrapAngle(-0.5), -0.5, 1e-15);
}

TEST(RigidBody, HoverIsAnEquilibrium) {
  const VehicleParameters p;
  QuadrotorState s = HoverState(p, {1, 2, 3}, 0.7);
  const double w2 = HoverSquaredSpeed(p);
  for (int i = 0; i < 1000; ++i) s = StepQuadrotor(p, s, {w2, w2, w2, w2}, {}, 1e-3);
  EXPECT_LT((s.p_W - Eigen::Vector3d(1, 2, 3)).norm(), 1e-12);
  EXPECT_LT(s.v_W.norm(), 1e-12);
  EXPECT_NEAR(StateRpy(s)(2), 0.7, 1e-12);
}

TEST(RigidBody, TorqueFreeTumbleConservesMomentumAndEnergy) {
  VehicleParameters p;
  p.inertia = Eigen::Vector3d(2.0e-5, 3.0e-5, 4.5e-5).asDiagonal();
  p.rotor.time_constant = 0.0;
  QuadrotorState s;
  s.w_B = Eigen::Vector3d(3.0, -8.0, 5.0);
  const Eigen::Vector3d L0 = s.q_WB * (p.inertia * s.w_B);
  const double E0 = s.w_B.dot(p.inertia * s.w_B);
  // Zero squared speeds: no thrust, no moment; the body falls and tumbles.
  for (int i = 0; i < 2000; ++i) s = StepQuadrotor(p, s, {0, 0, 0, 0}, {}, 5e-4);
  const Eigen::Vector3d L1 = s.q_WB * (p.inertia * s.w_B);
  EXPECT_LT((L1 - L0).norm(), 1e-9 * L0.norm());
  EXPECT_NEAR(s.w_B.dot(p.inertia * s.w_B), E0, 1e-9 * E0);
  // Free fall for 1 s.
  EXPECT_NEAR(s.p_W.z(), -0.5 * p.gravity, 1e-9);
}

TEST(RigidBody, MotorLagIsFirstOrder) {
  const VehicleParameters p;  // 20 ms
  QuadrotorState s = HoverState(p, {0, 0, 1});
  const double w_start = s.rotor_speed[0];
  const double target = 25.0;
  for (int i = 0; i < 20; ++i) s = StepQuadrotor(p, s, {target, target, target, target}, {}, 1e-3);
  const double expected =
      std::sqrt(target) + (w_start - std::sqrt(target)) * std::exp(-0.02 / p.rotor.time_constant);
  // RK4 truncation error of the linear lag, (dt / tau)^5 / 120 per step, is about 1e-9 per step.
  constexpr double kRk4Tol = 1e-7;
  EXPECT_NEAR(s.rotor_speed[0], expected, kRk4Tol);
}

TEST(RigidBody, EulerFormAgreesWithQuaternionForm) {
  // Same instantaneous derivative: compare one tiny step of the quaternion plant with the
  // 12-state derivative.
  const VehicleParameters p;
  QuadrotorState s;
  s.p_W = {0.1, 0.2, 0.3};
  s.v_W = {0.5, -0.2, 0.1};
  const Eigen::Vector3d rpy(0.3, -0.2, 0.9);
  s.q_WB = Eigen::Quaterniond(RotationFromRpy(rpy(0), rpy(1), rpy(2)));
  s.w_B = {1.0, -2.0, 0.5};
  const RotorArray w2{14.0, 19.0, 17.0, 15.5};
  Eigen::Matrix<double, 12, 1> x;
  x << s.p_W, rpy, s.v_W, s.w_B;
  const Eigen::Matrix<double, 12, 1> xd =
      EulerStateDerivative<double>(p, x, Eigen::Vector4d(w2[0], w2[1], w2[2], w2[3]));
  constexpr double h = 1e-6;
  const QuadrotorState s1 = StepRigidBody(p, s, [&](double) { return w2; }, 0.0, {}, h);
  EXPECT_TRUE(((s1.v_W - s.v_W) / h).isApprox(xd.segment<3>(6), 1e-5));
  EXPECT_TRUE(((s1.w_B - s.w_B) / h).isApprox(xd.segment<3>(9), 1e-5));
  Eigen::Vector3d drpy = StateRpy(s1) - rpy;
  EXPECT_TRUE((drpy / h).isApprox(xd.segment<3>(3), 1e-5));
  EXPECT_THAT(ThrowMessage([&] { StepQuadrotor(p, s, w2, {}, 0.0); }),
              HasSubstr("dt = 0"));
  EXPECT_THAT(ThrowMessage([&] { StepRigidBody(p, s, [&](double) { return w2; }, 0.0, {}, -1.0); }),
              HasSubstr("dt = -1"));
}

}  // namespace
}  // namespace clutterfly::model
