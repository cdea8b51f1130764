#include "clutterfly/model/vehicle_yaml.h"

#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace clutterfly::model {
namespace {

// Decodes the UTF-8 sequence at text[*at] into *code_point and advances *at; false if the bytes
// there are not well-formed UTF-8 (a stray continuation byte, a truncated sequence, an overlong
// form, a surrogate or a value above U+10FFFF).
bool NextCodePoint(std::string_view text, size_t* at, char32_t* code_point) {
  const auto lead = static_cast<unsigned char>(text[*at]);
  int extra = 0;
  char32_t value = 0;
  if (lead < 0x80) {
    value = lead;
  } else if ((lead & 0xE0) == 0xC0) {
    extra = 1;
    value = lead & 0x1F;
  } else if ((lead & 0xF0) == 0xE0) {
    extra = 2;
    value = lead & 0x0F;
  } else if ((lead & 0xF8) == 0xF0) {
    extra = 3;
    value = lead & 0x07;
  } else {
    return false;
  }
  if (text.size() - *at <= static_cast<size_t>(extra)) return false;
  for (int k = 1; k <= extra; ++k) {
    const auto next = static_cast<unsigned char>(text[*at + k]);
    if ((next & 0xC0) != 0x80) return false;
    value = (value << 6) | (next & 0x3F);
  }
  constexpr char32_t kSmallest[4] = {0, 0x80, 0x800, 0x10000};
  if (value < kSmallest[extra] || value > 0x10FFFF || (value >= 0xD800 && value <= 0xDFFF)) {
    return false;
  }
  *at += extra + 1;
  *code_point = value;
  return true;
}

// Offset of the first byte that is not well-formed UTF-8, or npos.
size_t FirstNonUtf8(std::string_view text) {
  size_t at = 0;
  char32_t ignored = 0;
  while (at < text.size()) {
    if (!NextCodePoint(text, &at, &ignored)) return at;
  }
  return std::string_view::npos;
}

// `text` (well-formed UTF-8) as a YAML double-quoted scalar that yaml-cpp reads back to the same
// bytes: quote and backslash escaped, and every code point that YAML does not allow raw or that
// a reader may alter (controls, DEL, C1 controls, line and paragraph separators, the byte order
// mark, noncharacters) written as an escape; other text stays as it is.
std::string DoubleQuoted(std::string_view text) {
  std::string out = "\"";
  size_t at = 0;
  while (at < text.size()) {
    const size_t begin = at;
    char32_t c = 0;
    if (!NextCodePoint(text, &at, &c)) {
      throw std::invalid_argument("vehicle name: byte " + std::to_string(begin) +
                                  " is not UTF-8, which YAML cannot hold");
    }
    const bool noncharacter = (c >= 0xFDD0 && c <= 0xFDEF) || (c & 0xFFFE) == 0xFFFE;
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c < 0x20 || (c >= 0x7F && c < 0xA0) || c == 0x2028 || c == 0x2029 || c == 0xFEFF ||
               noncharacter) {
      char escape[12];
      const auto value = static_cast<unsigned>(c);
      if (c <= 0xFF) {
        std::snprintf(escape, sizeof escape, "\\x%02X", value);
      } else if (c <= 0xFFFF) {
        std::snprintf(escape, sizeof escape, "\\u%04X", value);
      } else {
        std::snprintf(escape, sizeof escape, "\\U%08X", value);
      }
      out += escape;
    } else {
      out.append(text.substr(begin, at - begin));
    }
  }
  out += '"';
  return out;
}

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

  // A string of well-formed UTF-8 (what a YAML file can hold, so that it writes back).
  std::string StringOr(const std::string& key, const std::string& fallback) {
    seen_.insert(key);
    const YAML::Node v = node_[key];
    if (!v) return fallback;
    if (!v.IsScalar()) Error(v, "key " + Path(key) + ": expected a string");
    const std::string text = v.as<std::string>();
    const size_t bad = FirstNonUtf8(text);
    if (bad != std::string::npos) {
      Error(v, "key " + Path(key) + ": expected UTF-8 text, but byte " + std::to_string(bad) +
                   " of the string is not");
    }
    return text;
  }

  Section Child(const std::string& key) { return Section(Get(key), source_, Path(key)); }

  // Throws on keys that were never asked for.
  void Finish() const {
    for (const auto& kv : node_) {
      // A key that is itself a sequence or a mapping ("? [a, b]") is never one of ours.
      if (!kv.first.IsScalar() && !kv.first.IsNull()) {
        Error(kv.first, "unknown key in " + (path_.empty() ? std::string("the top level") : path_) +
                            ": a sequence or mapping used as a key");
      }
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
  o << "name: " << DoubleQuoted(p.name) << "\n"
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
