#include "clutterfly/sysid/sysid_report.h"

#include <cmath>
#include <cstdio>
#include <string>

#include <yaml-cpp/yaml.h>

#include "clutterfly/io/text_fields.h"
#include "clutterfly/model/vehicle_yaml.h"

namespace clutterfly::sysid {
namespace {

std::string Fmt(const char* format, double a, double b = 0.0, double c = 0.0) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), format, a, b, c);
  return buf;
}

// Numbers in the YAML report: full precision, NaN as .nan.
void EmitNumber(YAML::Emitter& y, double v) {
  if (std::isnan(v)) {
    y << YAML::Value << ".nan";
  } else {
    y << YAML::Value << io::FormatDouble(v);
  }
}

}  // namespace

std::string FittedVehicleYaml(const SysidResult& r) {
  std::string out;
  out += "# Fitted by clutterfly sysid (docs/sysid.md): status " +
         std::string(SysidStatusName(r.status)) + "\n";
  out += "# " + r.message + "\n";
  out += "# parameter            start          fitted         standard error\n";
  for (const ParameterEstimate& e : r.estimates) {
    char line[200];
    if (e.fitted) {
      std::snprintf(line, sizeof(line), "#   %-20s %-14.7g %-14.7g %.3g %s (%.3g %%)\n",
                    ParameterName(e.parameter), e.start, e.value, e.standard_error,
                    ParameterUnit(e.parameter), 100.0 * e.standard_error / std::abs(e.value));
    } else {
      std::snprintf(line, sizeof(line), "#   %-20s %-14.7g (held)\n", ParameterName(e.parameter),
                    e.value);
    }
    out += line;
  }
  for (const ChannelResidual& c : r.residuals) {
    out += "# residual " + c.channel + ": RMS " + Fmt("%.4g", c.rms_start) + " " + c.unit +
           " with the starting values, " + Fmt("%.4g", c.rms_fit) + " " + c.unit + " fitted (" +
           std::to_string(c.count) + " samples)\n";
  }
  for (const DataIssue& i : r.issues) {
    out += "# issue (" + std::string(IssueKindName(i.kind)) + "): " + i.message + "\n";
  }
  out += model::VehicleToYaml(r.fitted);
  return out;
}

std::string SysidReportYaml(const SysidResult& r) {
  YAML::Emitter y;
  y << YAML::BeginMap;
  y << YAML::Key << "status" << YAML::Value << SysidStatusName(r.status);
  y << YAML::Key << "message" << YAML::Value << r.message;
  y << YAML::Key << "segments" << YAML::Value << r.num_segments;
  y << YAML::Key << "residual_count" << YAML::Value << r.num_residuals;
  y << YAML::Key << "iterations" << YAML::Value << r.iterations;
  y << YAML::Key << "reduced_chi_square";
  EmitNumber(y, r.reduced_chi_square);
  y << YAML::Key << "parameters" << YAML::Value << YAML::BeginMap;
  for (const ParameterEstimate& e : r.estimates) {
    y << YAML::Key << ParameterName(e.parameter) << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "unit" << YAML::Value << ParameterUnit(e.parameter);
    y << YAML::Key << "fitted" << YAML::Value << e.fitted;
    y << YAML::Key << "start";
    EmitNumber(y, e.start);
    y << YAML::Key << "value";
    EmitNumber(y, e.value);
    y << YAML::Key << "standard_error";
    EmitNumber(y, e.standard_error);
    y << YAML::Key << "relative_change";
    EmitNumber(y, e.start != 0.0 ? e.value / e.start - 1.0 : 0.0);
    y << YAML::EndMap;
  }
  y << YAML::EndMap;
  y << YAML::Key << "gyro_bias_rad_s" << YAML::Value << YAML::BeginSeq;
  for (size_t l = 0; l < r.gyro_bias.size(); ++l) {
    y << YAML::BeginMap;
    y << YAML::Key << "value" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int a = 0; a < 3; ++a) y << io::FormatDouble(r.gyro_bias[l](a));
    y << YAML::EndSeq;
    y << YAML::Key << "standard_error" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int a = 0; a < 3; ++a) {
      const double v = l < r.gyro_bias_standard_error.size() ? r.gyro_bias_standard_error[l](a)
                                                             : NAN;
      y << (std::isnan(v) ? std::string(".nan") : io::FormatDouble(v));
    }
    y << YAML::EndSeq << YAML::EndMap;
  }
  y << YAML::EndSeq;
  y << YAML::Key << "residuals" << YAML::Value << YAML::BeginMap;
  for (const ChannelResidual& c : r.residuals) {
    y << YAML::Key << c.channel << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "unit" << YAML::Value << c.unit;
    y << YAML::Key << "count" << YAML::Value << c.count;
    y << YAML::Key << "rms_start";
    EmitNumber(y, c.rms_start);
    y << YAML::Key << "rms_fit";
    EmitNumber(y, c.rms_fit);
    y << YAML::EndMap;
  }
  y << YAML::EndMap;
  y << YAML::Key << "correlation" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "parameters" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (Parameter p : r.fitted_parameters) y << ParameterName(p);
  y << YAML::EndSeq;
  y << YAML::Key << "matrix" << YAML::Value << YAML::BeginSeq;
  for (Eigen::Index i = 0; i < r.correlation.rows(); ++i) {
    y << YAML::Flow << YAML::BeginSeq;
    for (Eigen::Index j = 0; j < r.correlation.cols(); ++j) {
      y << Fmt("%.4f", r.correlation(i, j));
    }
    y << YAML::EndSeq;
  }
  y << YAML::EndSeq << YAML::EndMap;
  y << YAML::Key << "issues" << YAML::Value << YAML::BeginSeq;
  for (const DataIssue& i : r.issues) {
    y << YAML::BeginMap;
    y << YAML::Key << "kind" << YAML::Value << IssueKindName(i.kind);
    y << YAML::Key << "severity" << YAML::Value
      << (i.severity == IssueSeverity::kError ? "error" : "warning");
    y << YAML::Key << "source" << YAML::Value << i.source;
    y << YAML::Key << "channel" << YAML::Value << i.channel;
    y << YAML::Key << "t_begin";
    EmitNumber(y, i.t_begin);
    y << YAML::Key << "t_end";
    EmitNumber(y, i.t_end);
    y << YAML::Key << "message" << YAML::Value << i.message;
    y << YAML::EndMap;
  }
  y << YAML::EndSeq;
  y << YAML::EndMap;
  return std::string(y.c_str()) + "\n";
}

std::string PredictionsCsv(const SysidResult& r) {
  std::string out =
      "log,segment,t,px,py,pz,px_pred,py_pred,pz_pred,roll,pitch,yaw,roll_pred,pitch_pred,"
      "yaw_pred,gx,gy,gz,gx_pred,gy_pred,gz_pred\n";
  auto field = [&](double v) {
    out += ',';
    if (!std::isnan(v)) out += io::FormatDouble(v);
  };
  for (const PredictionSample& s : r.predictions) {
    out += std::to_string(s.log) + "," + std::to_string(s.segment) + "," + io::FormatDouble(s.t);
    for (int a = 0; a < 3; ++a) field(s.measured_position(a));
    for (int a = 0; a < 3; ++a) field(s.predicted_position(a));
    for (int a = 0; a < 3; ++a) field(s.measured_rpy(a));
    for (int a = 0; a < 3; ++a) field(s.predicted_rpy(a));
    for (int a = 0; a < 3; ++a) field(s.measured_gyro(a));
    for (int a = 0; a < 3; ++a) field(s.predicted_gyro(a));
    out += '\n';
  }
  return out;
}

}  // namespace clutterfly::sysid
