#include "clutterfly/sysid/flight_data.h"

#include <array>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

#include "clutterfly/io/atomic_file.h"
#include "clutterfly/io/text_fields.h"

namespace clutterfly::sysid {
namespace {

// Every column the format knows, in the order FlightDataToCsv() writes them.
constexpr std::array<const char*, 20> kColumns = {
    "t",     "px",     "py",     "pz",     "qw",     "qx",     "qy",        "qz",
    "gx",    "gy",     "gz",     "w2_1",   "w2_2",   "w2_3",   "w2_4",      "duty_1",
    "duty_2", "duty_3", "duty_4", "battery_v"};
enum Column { kT = 0, kPx = 1, kQw = 4, kGx = 8, kW2 = 11, kDuty = 15, kVolt = 19 };

[[noreturn]] void Fail(const std::string& source, size_t line, const std::string& what) {
  throw std::invalid_argument(source + ":" + std::to_string(line) + ": " + what);
}

// Comma-separated fields with blanks trimmed; unlike io::SplitCsvFields() a trailing empty
// field is kept, because an empty last column is meaningful here (no command in that row).
std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      fields.push_back(io::Trim(line.substr(start)));
      return fields;
    }
    fields.push_back(io::Trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

std::string AllColumns() {
  std::string s;
  for (const char* c : kColumns) {
    if (!s.empty()) s += ", ";
    s += c;
  }
  return s;
}

}  // namespace

FlightData ParseFlightDataCsv(const std::string& text, const std::string& source) {
  FlightData data;
  data.source = source;
  const std::vector<std::string_view> lines = io::SplitLines(text);
  std::array<int, kColumns.size()> where;  // column -> field index, -1 if absent
  where.fill(-1);
  size_t num_fields = 0;
  bool have_header = false;
  size_t header_line = 0;
  double last_t = -INFINITY;
  for (size_t li = 0; li < lines.size(); ++li) {
    const size_t line_no = li + 1;
    const std::string_view line = io::Trim(lines[li]);
    if (line.empty() || line.front() == '#') continue;
    const std::vector<std::string_view> fields = SplitFields(line);
    if (!have_header) {
      have_header = true;
      header_line = line_no;
      num_fields = fields.size();
      for (size_t f = 0; f < fields.size(); ++f) {
        const std::string name(fields[f]);
        int found = -1;
        for (size_t c = 0; c < kColumns.size(); ++c) {
          if (name == kColumns[c]) found = static_cast<int>(c);
        }
        if (found < 0) {
          Fail(source, line_no, "unknown column '" + name + "': expected one of " + AllColumns());
        }
        if (where[found] >= 0) Fail(source, line_no, "column '" + name + "' appears twice");
        where[found] = static_cast<int>(f);
      }
      auto require = [&](int first, int count, const std::string& group) {
        for (int c = first; c < first + count; ++c) {
          if (where[c] < 0) {
            Fail(source, line_no,
                 std::string("missing column '") + kColumns[c] + "' (" + group + ")");
          }
        }
      };
      require(kT, 1, "time");
      require(kPx, 7, "motion-capture pose px py pz qw qx qy qz");
      require(kGx, 3, "gyro gx gy gz");
      const bool any_w2 = where[kW2] >= 0 || where[kW2 + 1] >= 0 || where[kW2 + 2] >= 0 ||
                          where[kW2 + 3] >= 0;
      const bool any_duty = where[kDuty] >= 0 || where[kDuty + 1] >= 0 ||
                            where[kDuty + 2] >= 0 || where[kDuty + 3] >= 0 || where[kVolt] >= 0;
      if (!any_w2 && !any_duty) {
        Fail(source, line_no,
             "missing motor command columns: expected w2_1..w2_4 (squared speeds) or "
             "duty_1..duty_4 with battery_v");
      }
      if (any_w2) require(kW2, 4, "squared-speed command w2_1..w2_4");
      if (any_duty) {
        require(kDuty, 4, "duty command duty_1..duty_4");
        require(kVolt, 1, "battery voltage of the duty command");
      }
      continue;
    }
    if (fields.size() != num_fields) {
      Fail(source, line_no,
           "expected " + std::to_string(num_fields) + " fields (as the header on line " +
               std::to_string(header_line) + "), got " + std::to_string(fields.size()));
    }
    // Reads columns [first, first + count): all empty -> false, all numbers -> true.
    std::array<double, kColumns.size()> value{};
    auto group = [&](int first, int count, const std::string& name) -> bool {
      int empty = 0;
      for (int c = first; c < first + count; ++c) {
        if (where[c] < 0) continue;
        const std::string_view f = fields[static_cast<size_t>(where[c])];
        if (f.empty()) {
          ++empty;
          continue;
        }
        if (!io::ParseFiniteDouble(f, &value[c])) {
          Fail(source, line_no,
               std::string("column '") + kColumns[c] + "' = '" + std::string(f) +
                   "': expected a finite number");
        }
      }
      int present = 0;
      for (int c = first; c < first + count; ++c) present += where[c] >= 0 ? 1 : 0;
      if (empty == present) return false;
      if (empty != 0) {
        Fail(source, line_no,
             name + " is only partly filled (" + std::to_string(present - empty) + " of " +
                 std::to_string(present) + " fields): fill all or leave all empty");
      }
      return true;
    };
    FlightSample s;
    if (!group(kT, 1, "time")) Fail(source, line_no, "column 't' is empty: every row needs a time");
    s.t = value[kT];
    if (s.t < last_t) {
      std::ostringstream m;
      m.precision(17);
      m << "time t = " << s.t << " is before the previous row's " << last_t
        << ": expected non-decreasing times";
      Fail(source, line_no, m.str());
    }
    last_t = s.t;
    if (group(kPx, 7, "the pose (px py pz qw qx qy qz)")) {
      PoseMeasurement pose;
      pose.p_W = Eigen::Vector3d(value[kPx], value[kPx + 1], value[kPx + 2]);
      Eigen::Quaterniond q(value[kQw], value[kQw + 1], value[kQw + 2], value[kQw + 3]);
      const double n = q.norm();
      if (!(std::abs(n - 1.0) <= 1e-2)) {
        Fail(source, line_no,
             "quaternion (qw qx qy qz) has norm " + std::to_string(n) +
                 ": expected a unit quaternion (within 1e-2)");
      }
      pose.q_WB = q.normalized();
      s.pose = pose;
    }
    if (group(kGx, 3, "the gyro (gx gy gz)")) {
      s.gyro = Eigen::Vector3d(value[kGx], value[kGx + 1], value[kGx + 2]);
    }
    const bool w2 = where[kW2] >= 0 && group(kW2, 4, "the squared-speed command (w2_1..w2_4)");
    const bool duty =
        where[kDuty] >= 0 && group(kDuty, 5, "the duty command (duty_1..duty_4, battery_v)");
    if (w2 && duty) {
      Fail(source, line_no, "both w2_* and duty_* commands given: expected one per row");
    }
    if (w2 || duty) {
      MotorCommand c;
      model::RotorArray a{};
      const int first = w2 ? kW2 : kDuty;
      for (int i = 0; i < 4; ++i) a[static_cast<size_t>(i)] = value[first + i];
      if (w2) {
        for (int i = 0; i < 4; ++i) {
          if (a[static_cast<size_t>(i)] < 0.0) {
            Fail(source, line_no,
                 "column 'w2_" + std::to_string(i + 1) + "' = " +
                     std::to_string(a[static_cast<size_t>(i)]) + ": expected >= 0");
          }
        }
        c.squared_speeds = a;
      } else {
        for (int i = 0; i < 4; ++i) {
          const double d = a[static_cast<size_t>(i)];
          if (!(d >= 0.0 && d <= 1.0)) {
            Fail(source, line_no,
                 "column 'duty_" + std::to_string(i + 1) + "' = " + std::to_string(d) +
                     ": expected a duty fraction in [0, 1]");
          }
        }
        if (!(value[kVolt] > 0.0)) {
          Fail(source, line_no,
               "column 'battery_v' = " + std::to_string(value[kVolt]) + ": expected > 0 volts");
        }
        c.duty = a;
        c.battery_voltage = value[kVolt];
      }
      s.command = c;
    }
    data.samples.push_back(s);
  }
  if (!have_header) {
    Fail(source, lines.size(), "no header line: expected a line naming the columns (" +
                                   AllColumns() + ")");
  }
  return data;
}

FlightData ReadFlightDataCsv(const std::string& path) {
  return ParseFlightDataCsv(io::ReadFile(path), path);
}

std::string FlightDataToCsv(const FlightData& data) {
  bool any_w2 = false, any_duty = false;
  for (const FlightSample& s : data.samples) {
    if (s.command && s.command->squared_speeds) any_w2 = true;
    if (s.command && s.command->duty) any_duty = true;
  }
  if (!any_w2 && !any_duty) any_w2 = true;  // a header the reader accepts
  std::string out = "# clutterfly flight log (docs/sysid.md)";
  if (!data.source.empty()) out += "; source: " + data.source;
  out += "\n";
  std::vector<int> columns;
  for (int c = 0; c < kW2; ++c) columns.push_back(c);
  if (any_w2) {
    for (int c = kW2; c < kW2 + 4; ++c) columns.push_back(c);
  }
  if (any_duty) {
    for (int c = kDuty; c <= kVolt; ++c) columns.push_back(c);
  }
  for (size_t i = 0; i < columns.size(); ++i) {
    out += (i ? "," : "");
    out += kColumns[static_cast<size_t>(columns[i])];
  }
  out += "\n";
  for (const FlightSample& s : data.samples) {
    std::array<std::string, kColumns.size()> f;
    f[kT] = io::FormatDouble(s.t);
    if (s.pose) {
      for (int i = 0; i < 3; ++i) f[kPx + i] = io::FormatDouble(s.pose->p_W(i));
      f[kQw] = io::FormatDouble(s.pose->q_WB.w());
      f[kQw + 1] = io::FormatDouble(s.pose->q_WB.x());
      f[kQw + 2] = io::FormatDouble(s.pose->q_WB.y());
      f[kQw + 3] = io::FormatDouble(s.pose->q_WB.z());
    }
    if (s.gyro) {
      for (int i = 0; i < 3; ++i) f[kGx + i] = io::FormatDouble((*s.gyro)(i));
    }
    if (s.command && s.command->squared_speeds) {
      for (int i = 0; i < 4; ++i) {
        f[kW2 + i] = io::FormatDouble((*s.command->squared_speeds)[static_cast<size_t>(i)]);
      }
    }
    if (s.command && s.command->duty) {
      for (int i = 0; i < 4; ++i) {
        f[kDuty + i] = io::FormatDouble((*s.command->duty)[static_cast<size_t>(i)]);
      }
      f[kVolt] = io::FormatDouble(s.command->battery_voltage);
    }
    for (size_t i = 0; i < columns.size(); ++i) {
      out += (i ? "," : "");
      out += f[static_cast<size_t>(columns[i])];
    }
    out += "\n";
  }
  return out;
}

void WriteFlightDataCsv(const std::string& path, const FlightData& data) {
  io::WriteFileAtomically(path, FlightDataToCsv(data));
}

}  // namespace clutterfly::sysid
