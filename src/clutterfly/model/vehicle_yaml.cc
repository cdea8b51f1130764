#include "clutterfly/model/vehicle_yaml.h"

#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace clutterfly::model {
namespace {

// Walks a mapping, remembering which keys were read so that unknown keys can be reported.
class Section {
 public:
  Section(const YAML::Node& node, std::string source, std::string path)
      : node_(node), source_(std::move(source)), path_(std::move(path)) {
    if (!node_.IsMap()) Error(node_, "expected a mapping");
  }

  double Number(const std::string& key) {
    const YAML::Node v = Get(key);
    return ToNumber(v, Path(key));
  }

  double NumberOr(const std::string& key, double fallback) {
    if (!node_[key]) {
      seen_.insert(key);
      return fallback;
    }
    return Number(key);
  }

  std::string StringOr(const std::string& key, const std::string& fallback) {
    seen_.insert(key);
    const YAML::Node v = node_[key];
    if (!v) return fallback;
    if (!v.IsScalar()) Error(v, "key " + Path(key) + ": expected a string");
    return v.as<std::string>();
  }

  Section Child(const std::string& key) { return Section(Get(key), source_, Path(key)); }

  // Throws on keys that were never asked for.
  void Finish() const {
    for (const auto& kv : node_) {
      const std::string key = kv.first.as<std::string>();
      if (!seen_.count(key)) {
        Error(kv.first, "unknown key " + Path(key) + " (misspelt? see docs/vehicle_format.md)");
      }
    }
  }

  [[noreturn]] void Error(const YAML::Node& at, const std::string& what) const {
    std::ostringstream msg;
    msg << source_;
    if (at.Mark().line >= 0) msg << ":" << at.Mark().line + 1;
    msg << ": " << what;
    throw std::invalid_argument(msg.str());
  }

 private:
  std::string Path(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }

  YAML::Node Get(const std::string& key) {
    seen_.insert(key);
    const YAML::Node v = node_[key];
    if (!v) Error(node_, "missing required key " + Path(key));
    return v;
  }

  double ToNumber(const YAML::Node& v, const std::string& key) const {
    if (!v.IsScalar()) Error(v, "key " + key + ": expected a number");
    try {
      return v.as<double>();
    } catch (const YAML::Exception&) {
      Error(v, "key " + key + ": expected a number, got '" + v.as<std::string>() + "'");
    }
  }

  YAML::Node node_;
  std::string source_;
  std::string path_;
  std::set<std::string> seen_;
};

VehicleParameters FromRoot(const YAML::Node& root, const std::string& source) {
  Section top(root, source, "");
  VehicleParameters p;
  p.name = top.StringOr("name", "vehicle");
  p.mass = top.Number("mass_kg");
  p.gravity = top.NumberOr("gravity_m_per_s2", 9.81);
  p.arm_length = top.Number("arm_length_m");
  p.linear_drag = top.NumberOr("linear_drag_kg_per_s", 0.0);
  {
    Section in = top.Child("inertia_kg_m2");
    const double xx = in.Number("xx"), yy = in.Number("yy"), zz = in.Number("zz");
    const double xy = in.NumberOr("xy", 0.0), xz = in.NumberOr("xz", 0.0),
                 yz = in.NumberOr("yz", 0.0);
    in.Finish();
    p.inertia << xx, xy, xz, xy, yy, yz, xz, yz, zz;
  }
  {
    Section r = top.Child("rotors");
    p.rotor.kf = r.Number("kf_newton_per_speed2");
    p.rotor.km = r.Number("km_newton_metre_per_speed2");
    p.rotor.min_squared_speed = r.Number("min_squared_speed");
    p.rotor.max_squared_speed = r.Number("max_squared_speed");
    p.rotor.time_constant = r.Number("time_constant_s");
    r.Finish();
  }
  {
    Section d = top.Child("duty_map");
    p.duty_map.alpha = d.Number("alpha");
    p.duty_map.beta = d.Number("beta_speed2");
    p.duty_map.nominal_voltage = d.Number("nominal_voltage_v");
    d.Finish();
  }
  {
    Section b = top.Child("battery");
    p.battery.full_voltage = b.Number("full_voltage_v");
    p.battery.empty_voltage = b.Number("empty_voltage_v");
    p.battery.capacity_mah = b.Number("capacity_mah");
    p.battery.internal_resistance = b.Number("internal_resistance_ohm");
    p.battery.max_current_per_motor = b.Number("max_current_per_motor_a");
    p.battery.initial_charge = b.Number("initial_charge");
    p.battery.measurement_time_constant = b.Number("measurement_time_constant_s");
    b.Finish();
  }
  {
    Section a = top.Child("attitude_controller");
    p.attitude.rate_hz = a.Number("rate_hz");
    p.attitude.kp_roll_pitch = a.Number("kp_roll_pitch_duty_per_rad");
    p.attitude.kd_roll_pitch = a.Number("kd_roll_pitch_duty_per_rad_s");
    p.attitude.kp_yaw = a.Number("kp_yaw_duty_per_rad");
    p.attitude.kd_yaw = a.Number("kd_yaw_duty_per_rad_s");
    a.Finish();
  }
  top.Finish();
  try {
    ValidateVehicle(p);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(source + ": " + e.what());
  }
  return p;
}

}  // namespace

VehicleParameters ParseVehicle(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(source + ":" + std::to_string(e.mark.line + 1) +
                                ": not valid YAML: " + e.msg);
  }
  if (!root || root.IsNull()) throw std::invalid_argument(source + ": empty vehicle file");
  return FromRoot(root, source);
}

VehicleParameters LoadVehicle(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot open vehicle file '" + path + "'");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ParseVehicle(buffer.str(), path);
}

std::string VehicleToYaml(const VehicleParameters& p) {
  std::ostringstream o;
  o.precision(17);
  o << "name: \"" << p.name << "\"\n"
    << "mass_kg: " << p.mass << "\n"
    << "gravity_m_per_s2: " << p.gravity << "\n"
    << "arm_length_m: " << p.arm_length << "\n"
    << "linear_drag_kg_per_s: " << p.linear_drag << "\n"
    << "inertia_kg_m2: {xx: " << p.inertia(0, 0) << ", yy: " << p.inertia(1, 1)
    << ", zz: " << p.inertia(2, 2) << ", xy: " << p.inertia(0, 1) << ", xz: " << p.inertia(0, 2)
    << ", yz: " << p.inertia(1, 2) << "}\n"
    << "rotors:\n"
    << "  kf_newton_per_speed2: " << p.rotor.kf << "\n"
    << "  km_newton_metre_per_speed2: " << p.rotor.km << "\n"
    << "  min_squared_speed: " << p.rotor.min_squared_speed << "\n"
    << "  max_squared_speed: " << p.rotor.max_squared_speed << "\n"
    << "  time_constant_s: " << p.rotor.time_constant << "\n"
    << "duty_map:\n"
    << "  alpha: " << p.duty_map.alpha << "\n"
    << "  beta_speed2: " << p.duty_map.beta << "\n"
    << "  nominal_voltage_v: " << p.duty_map.nominal_voltage << "\n"
    << "battery:\n"
    << "  full_voltage_v: " << p.battery.full_voltage << "\n"
    << "  empty_voltage_v: " << p.battery.empty_voltage << "\n"
    << "  capacity_mah: " << p.battery.capacity_mah << "\n"
    << "  internal_resistance_ohm: " << p.battery.internal_resistance << "\n"
    << "  max_current_per_motor_a: " << p.battery.max_current_per_motor << "\n"
    << "  initial_charge: " << p.battery.initial_charge << "\n"
    << "  measurement_time_constant_s: " << p.battery.measurement_time_constant << "\n"
    << "attitude_controller:\n"
    << "  rate_hz: " << p.attitude.rate_hz << "\n"
    << "  kp_roll_pitch_duty_per_rad: " << p.attitude.kp_roll_pitch << "\n"
    << "  kd_roll_pitch_duty_per_rad_s: " << p.attitude.kd_roll_pitch << "\n"
    << "  kp_yaw_duty_per_rad: " << p.attitude.kp_yaw << "\n"
    << "  kd_yaw_duty_per_rad_s: " << p.attitude.kd_yaw << "\n";
  return o.str();
}

}  // namespace clutterfly::model
