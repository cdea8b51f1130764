#include "clutterfly/report/report.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "clutterfly/io/atomic_file.h"
#include "clutterfly/report/report_template.h"

#ifndef CLUTTERFLY_REPORT_ASSETS_DIR
#error "CLUTTERFLY_REPORT_ASSETS_DIR must be defined by the build"
#endif

namespace clutterfly::report {
namespace {

using Json = nlohmann::json;

constexpr const char* kThree = "three/build/three.module.min.js";
constexpr const char* kOrbit = "three/examples/jsm/controls/OrbitControls.js";
constexpr const char* kPlotly = "plotly.js-dist-min/plotly.min.js";

// `x` rounded to `digits` significant digits: keeps the embedded JSON small without losing
// anything a plot or a 3-D view can show.
double Round(double x, int digits) {
  if (!std::isfinite(x) || x == 0.0) return std::isfinite(x) ? x : 0.0;
  return std::stod(fmt::format("{:.{}g}", x, digits));
}

Json Vec(const Eigen::Vector3d& v, int digits = 9) {
  return Json::array({Round(v.x(), digits), Round(v.y(), digits), Round(v.z(), digits)});
}

Json Series(const std::vector<double>& v, int digits) {
  Json a = Json::array();
  for (double x : v) a.push_back(Round(x, digits));
  return a;
}

Json Mesh(const TriangleMesh& mesh) {
  Json vertices = Json::array();
  for (int i = 0; i < mesh.vertices.cols(); ++i) {
    for (int c = 0; c < 3; ++c) vertices.push_back(Round(mesh.vertices(c, i), 9));
  }
  Json triangles = Json::array();
  for (const auto& t : mesh.triangles) {
    for (int c = 0; c < 3; ++c) triangles.push_back(t[c]);
  }
  return {{"vertices", std::move(vertices)}, {"triangles", std::move(triangles)}};
}

Json Track(const ReportTrack& track) {
  const size_t n = track.t.size();
  if (static_cast<size_t>(track.position.cols()) != n ||
      (!track.speed.empty() && track.speed.size() != n) ||
      (!track.tracking_error.empty() && track.tracking_error.size() != n)) {
    throw std::invalid_argument("report track '" + track.name + "': " + std::to_string(n) +
                                " times but " + std::to_string(track.position.cols()) +
                                " positions, " + std::to_string(track.speed.size()) + " speeds, " +
                                std::to_string(track.tracking_error.size()) +
                                " errors; expected one each per time (speed, error may be empty)");
  }
  Json j = {{"name", track.name}, {"t", Series(track.t, 7)}};
  const char* names[3] = {"x", "y", "z"};
  for (int c = 0; c < 3; ++c) {
    std::vector<double> v(n);
    for (size_t i = 0; i < n; ++i) v[i] = track.position(c, static_cast<Eigen::Index>(i));
    j[names[c]] = Series(v, 7);
  }
  j["speed"] = Series(track.speed, 6);
  j["error"] = Series(track.tracking_error, 5);
  return j;
}

Json Rows4(const Eigen::Matrix4Xd& m) {
  Json rows = Json::array();
  for (int r = 0; r < 4; ++r) {
    std::vector<double> v(m.cols());
    for (int i = 0; i < m.cols(); ++i) v[i] = m(r, i);
    rows.push_back(Series(v, 6));
  }
  return rows;
}

std::string EscapeHtml(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Tone(const std::string& tone) {
  return tone == "good" || tone == "bad" ? tone : "neutral";
}

std::string Base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < bytes.size()) {
    uint32_t v = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string ReadAsset(const std::string& assets_dir, const char* relative) {
  const std::filesystem::path path = std::filesystem::path(assets_dir) / relative;
  try {
    return io::ReadFile(path.string());
  } catch (const io::FileError&) {
    throw std::runtime_error("report assets: cannot read '" + path.string() +
                             "': run scripts/setup.sh (it installs the npm packages three and "
                             "plotly.js-dist-min into report_assets/node_modules), or set "
                             "CLUTTERFLY_ASSETS_DIR to a folder that holds them");
  }
}

// Replaces every @@NAME@@ in `text` with values[NAME] in one pass (so inserted text is never
// scanned for placeholders again).
std::string Substitute(const std::string& text, const std::map<std::string, std::string>& values) {
  std::string out;
  out.reserve(text.size());
  size_t pos = 0;
  while (true) {
    const size_t open = text.find("@@", pos);
    if (open == std::string::npos) break;
    const size_t close = text.find("@@", open + 2);
    if (close == std::string::npos) break;
    const std::string name = text.substr(open + 2, close - open - 2);
    const auto it = values.find(name);
    if (it == values.end()) {
      out.append(text, pos, close - pos);  // not a placeholder: keep "@@...", rescan from close
      pos = close;
      continue;
    }
    out.append(text, pos, open - pos);
    out += it->second;
    pos = close + 2;
  }
  out.append(text, pos, std::string::npos);
  return out;
}

std::string Cards(const ReportData& data) {
  std::string html;
  for (const KeyNumber& k : data.key_numbers) {
    html += "    <div class=\"card " + Tone(k.tone) + "\"><div class=\"label\">" + EscapeHtml(k.label) +
            "</div><div class=\"value\">" + EscapeHtml(k.value) + "</div>";
    if (!k.detail.empty()) html += "<div class=\"detail\">" + EscapeHtml(k.detail) + "</div>";
    html += "</div>\n";
  }
  return html;
}

std::string StatisticsTable(const ReportData& data) {
  if (data.statistics.empty()) return "      <p class=\"empty\">No statistics recorded.</p>";
  std::string html = "      <table class=\"stats\" id=\"statistics\">\n";
  std::string section = "\x01";
  for (const StatisticRow& row : data.statistics) {
    if (row.section != section) {
      section = row.section;
      html += "        <tr><th class=\"section\" colspan=\"2\">" + EscapeHtml(section) + "</th></tr>\n";
    }
    html += "        <tr><td>" + EscapeHtml(row.name) + "</td><td class=\"value\">" +
            EscapeHtml(row.value) + "</td></tr>\n";
  }
  return html + "      </table>";
}

std::string Notes(const ReportData& data) {
  if (data.notes.empty()) return "";
  std::string html = "      <ul class=\"notes\">\n";
  for (const auto& n : data.notes) html += "        <li>" + EscapeHtml(n) + "</li>\n";
  return html + "      </ul>";
}

}  // namespace

std::string FindReportAssets() {
  const char* env = std::getenv("CLUTTERFLY_ASSETS_DIR");
  const std::string dir = (env != nullptr && *env != '\0') ? env : CLUTTERFLY_REPORT_ASSETS_DIR;
  for (const char* relative : {kThree, kOrbit, kPlotly}) {
    if (!std::filesystem::exists(std::filesystem::path(dir) / relative)) {
      throw std::runtime_error(
          "report assets not found: '" + (std::filesystem::path(dir) / relative).string() +
          "' is missing; run scripts/setup.sh (it installs three and plotly.js-dist-min into "
          "report_assets/node_modules), or set CLUTTERFLY_ASSETS_DIR to a folder that holds them" +
          std::string(env != nullptr && *env != '\0' ? " (CLUTTERFLY_ASSETS_DIR is set to '" + dir + "')"
                                                     : ""));
    }
  }
  return dir;
}

std::string ReportDataJson(const ReportData& data) {
  Json j;
  j["title"] = data.title;
  j["course"] = data.course;
  j["generator"] = data.generator;
  const ReportScene& s = data.scene;
  Json scene;
  scene["bounds"] = {{"min", Vec(s.bounds.min())}, {"max", Vec(s.bounds.max())}};
  scene["vehicle_radius"] = s.vehicle_radius;
  scene["start"] = Vec(s.start);
  scene["goal"] = Vec(s.goal);
  scene["waypoints"] = Json::array();
  for (const auto& w : s.waypoints) scene["waypoints"].push_back(Vec(w));
  scene["obstacles"] = Json::array();
  for (const auto& o : s.obstacles) {
    Json m = Mesh(o.mesh);
    m["name"] = o.name;
    scene["obstacles"].push_back(std::move(m));
  }
  // Instanced boxes: xmin, ymin, zmin, xmax, ymax, zmax per box, one flat array.
  if (!s.obstacle_boxes.empty()) {
    std::vector<double> flat;
    flat.reserve(6 * s.obstacle_boxes.size());
    for (const Eigen::AlignedBox3d& b : s.obstacle_boxes) {
      for (int k = 0; k < 3; ++k) flat.push_back(Round(b.min()[k], 9));
      for (int k = 0; k < 3; ++k) flat.push_back(Round(b.max()[k], 9));
    }
    scene["boxes"] = std::move(flat);
  }
  scene["inflated"] = Json::array();
  for (const auto& o : s.inflated_obstacles) {
    Json m = Mesh(o.mesh);
    m["name"] = o.name;
    scene["inflated"].push_back(std::move(m));
  }
  scene["regions"] = Json::array();
  for (const auto& r : s.regions) {
    Json m = Mesh(r.mesh);
    m["name"] = r.name;
    m["seed"] = Vec(r.seed);
    m["seed_kind"] = r.seed_kind;
    m["used"] = r.used;
    scene["regions"].push_back(std::move(m));
  }
  j["scene"] = std::move(scene);
  j["planned"] = data.planned ? Track(*data.planned) : Json(nullptr);
  j["flown"] = Json::array();
  for (const auto& f : data.flown) j["flown"].push_back(Track(f));
  if (data.rotors) {
    const ReportRotors& r = *data.rotors;
    if (static_cast<size_t>(r.values.cols()) != r.t.size() ||
        (r.planned.cols() != 0 && r.planned.cols() != r.values.cols())) {
      throw std::invalid_argument("report rotors: " + std::to_string(r.t.size()) + " times but " +
                                  std::to_string(r.values.cols()) + " commands and " +
                                  std::to_string(r.planned.cols()) +
                                  " planned commands; expected one per time (planned may be empty)");
    }
    j["rotors"] = {{"t", Series(r.t, 7)}, {"values", Rows4(r.values)},
                   {"planned", r.planned.cols() ? Rows4(r.planned) : Json(nullptr)},
                   {"min", r.min}, {"max", r.max}, {"unit", r.unit}};
  } else {
    j["rotors"] = nullptr;
  }
  if (data.limits) {
    const ReportLimits& l = *data.limits;
    const size_t n = l.t.size();
    if (l.speed.size() != n || l.acceleration.size() != n || l.thrust.size() != n || l.tilt_deg.size() != n) {
      throw std::invalid_argument("report limits: " + std::to_string(n) + " times but " +
                                  std::to_string(l.speed.size()) + " speeds, " +
                                  std::to_string(l.acceleration.size()) + " accelerations, " +
                                  std::to_string(l.thrust.size()) + " thrusts and " +
                                  std::to_string(l.tilt_deg.size()) + " tilts; expected one each per time");
    }
    if ((!l.jerk.empty() && l.jerk.size() != n) || (!l.body_rate.empty() && l.body_rate.size() != n)) {
      throw std::invalid_argument("report limits: " + std::to_string(n) + " times but " +
                                  std::to_string(l.jerk.size()) + " jerks and " +
                                  std::to_string(l.body_rate.size()) +
                                  " body rates; expected one each per time, or none");
    }
    auto bound = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
    j["limits"] = {{"t", Series(l.t, 7)},
                   {"speed", Series(l.speed, 6)},
                   {"acceleration", Series(l.acceleration, 6)},
                   {"thrust", Series(l.thrust, 6)},
                   {"tilt_deg", Series(l.tilt_deg, 5)},
                   {"max_speed", bound(l.max_speed)},
                   {"max_acceleration", bound(l.max_acceleration)},
                   {"min_thrust", l.min_thrust > 0.0 ? Json(l.min_thrust) : Json(nullptr)},
                   {"max_thrust", bound(l.max_thrust)},
                   {"max_tilt_deg", bound(l.max_tilt_deg)},
                   {"proven_max_speed", l.proven_max_speed},
                   {"proven_max_acceleration", l.proven_max_acceleration},
                   {"proven_min_thrust", l.proven_min_thrust},
                   {"proven_max_thrust", l.proven_max_thrust},
                   {"proven_max_tilt_deg", l.proven_max_tilt_deg},
                   // Drawn only when the limit is set: the series, or null.
                   {"jerk", l.jerk.empty() ? Json(nullptr) : Series(l.jerk, 6)},
                   {"body_rate", l.body_rate.empty() ? Json(nullptr) : Series(l.body_rate, 6)},
                   {"max_jerk", bound(l.max_jerk)},
                   {"max_body_rate", bound(l.max_body_rate)},
                   {"proven_max_jerk", bound(l.proven_max_jerk)},
                   {"proven_max_body_rate", bound(l.proven_max_body_rate)},
                   {"binding", l.binding}};
  } else {
    j["limits"] = nullptr;
  }
  std::string text = j.dump();
  // Inside <script> the text "</" could end the element: JSON allows "\/" for "/".
  std::string safe;
  safe.reserve(text.size());
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '<' && i + 1 < text.size() && text[i + 1] == '/') {
      safe += "<\\/";
      ++i;
    } else {
      safe += text[i];
    }
  }
  return safe;
}

std::string RenderReportHtml(const ReportData& data, const std::string& assets_dir) {
  const std::string three = ReadAsset(assets_dir, kThree);
  const std::string orbit = ReadAsset(assets_dir, kOrbit);
  std::string plotly = ReadAsset(assets_dir, kPlotly);
  if (plotly.find("</script") != std::string::npos) {
    throw std::runtime_error("report assets: '" + (std::filesystem::path(assets_dir) / kPlotly).string() +
                             "' contains '</script' and cannot be inlined");
  }
  const Json importmap = {{"imports",
                           {{"three", "data:text/javascript;base64," + Base64(three)},
                            {"three/addons/controls/OrbitControls.js",
                             "data:text/javascript;base64," + Base64(orbit)}}}};
  std::string badge;
  if (!data.badge.empty()) {
    badge = "<span class=\"badge " + std::string(data.badge_tone == "bad" ? "bad" : "good") + "\">" +
            EscapeHtml(data.badge) + "</span>";
  }
  const std::map<std::string, std::string> values = {
      {"GENERATOR", EscapeHtml(data.generator)},
      {"TITLE", EscapeHtml(data.title)},
      {"COURSE", EscapeHtml(data.course)},
      {"SUBTITLE", EscapeHtml(data.subtitle)},
      {"BADGE", badge},
      {"CARDS", Cards(data)},
      {"STATISTICS", StatisticsTable(data)},
      {"NOTES", Notes(data)},
      {"STYLE", internal::kCssTemplate},
      {"DATA", ReportDataJson(data)},
      {"PLOTLY", plotly},
      {"IMPORTMAP", importmap.dump()},
      {"APP", internal::kJsTemplate},
  };
  return Substitute(internal::kHtmlTemplate, values);
}

void WriteReport(const std::string& path, const ReportData& data, const std::string& assets_dir) {
  io::WriteFileAtomically(path, RenderReportHtml(data, assets_dir));
}

}  // namespace clutterfly::report
