#include "clutterfly/io/trajectory_json.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include "clutterfly/environment/text.h"
#include "clutterfly/io/atomic_file.h"
#include "clutterfly/io/text_fields.h"

namespace clutterfly::io {
namespace {

using Json = nlohmann::ordered_json;
using trajectory::PiecewisePolynomial;

constexpr const char* kDefaultGenerator = "clutterfly 0.1.0";
constexpr const char* kOutputNames[4] = {"x", "y", "z", "yaw"};

Json Vec(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

Json Matrix(const Eigen::MatrixXd& M) {
  Json rows = Json::array();
  for (int i = 0; i < M.rows(); ++i) {
    Json row = Json::array();
    for (int j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
    rows.push_back(std::move(row));
  }
  return rows;
}

Json NumberOrNull(double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); }

// Reads fields with messages "<source>: <json path>: expected ..., got ...".
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const std::string& path, const std::string& expected,
                         const Json* got) const {
    std::string message = source_ + ": " + path + ": expected " + expected;
    if (got != nullptr) {
      std::string text = got->dump();
      if (text.size() > 60) text = text.substr(0, 57) + "...";
      message += ", got " + text;
    } else {
      message += ", but it is missing";
    }
    throw std::invalid_argument(message);
  }

  const Json& Field(const Json& object, const std::string& path, const char* key) const {
    const auto it = object.find(key);
    if (it == object.end()) Fail(Join(path, key), "a value", nullptr);
    return *it;
  }

  const Json& Object(const Json& object, const std::string& path, const char* key) const {
    const Json& v = Field(object, path, key);
    if (!v.is_object()) Fail(Join(path, key), "an object", &v);
    return v;
  }

  double Number(const Json& v, const std::string& path) const {
    if (!v.is_number()) Fail(path, "a number", &v);
    const double x = v.get<double>();
    if (!std::isfinite(x)) Fail(path, "a finite number", &v);
    return x;
  }

  double NumberField(const Json& object, const std::string& path, const char* key) const {
    return Number(Field(object, path, key), Join(path, key));
  }

  double OptionalNumber(const Json& object, const std::string& path, const char* key,
                        double fallback) const {
    const auto it = object.find(key);
    if (it == object.end() || it->is_null()) return fallback;
    return Number(*it, Join(path, key));
  }

  // An integer that fits in [lo, hi]; the range is checked on the 64-bit value nlohmann holds,
  // as get<int>() would wrap (4294967297 would read as 1).
  int Integer(const Json& v, const std::string& path,
              int lo = std::numeric_limits<int>::min(),
              int hi = std::numeric_limits<int>::max()) const {
    if (!v.is_number_integer()) Fail(path, "an integer", &v);
    const bool in_range =
        v.is_number_unsigned()
            ? hi >= 0 && v.get<std::uint64_t>() <= static_cast<std::uint64_t>(hi)
            : v.get<std::int64_t>() >= lo && v.get<std::int64_t>() <= hi;
    if (!in_range) {
      Fail(path, "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]", &v);
    }
    return static_cast<int>(v.get<std::int64_t>());
  }

  std::string String(const Json& object, const std::string& path, const char* key,
                     const std::string& fallback) const {
    const auto it = object.find(key);
    if (it == object.end()) return fallback;
    if (!it->is_string()) Fail(Join(path, key), "a string", &*it);
    return it->get<std::string>();
  }

  Eigen::Vector3d Vector3(const Json& v, const std::string& path) const {
    if (!v.is_array() || v.size() != 3) Fail(path, "an array of 3 numbers [x, y, z]", &v);
    return {Number(v[0], path + "[0]"), Number(v[1], path + "[1]"), Number(v[2], path + "[2]")};
  }

  Eigen::MatrixXd MatrixOf(const Json& v, const std::string& path, int rows, int cols) const {
    const std::string shape = (rows >= 0 ? std::to_string(rows) : std::string("some")) +
                              " rows of " + (cols >= 0 ? std::to_string(cols) : std::string("n")) +
                              " numbers";
    if (!v.is_array() || v.empty() || (rows >= 0 && static_cast<int>(v.size()) != rows)) {
      Fail(path, "an array of " + shape, &v);
    }
    const int r = static_cast<int>(v.size());
    const int c = v[0].is_array() ? static_cast<int>(v[0].size()) : -1;
    if (c <= 0 || (cols >= 0 && c != cols)) Fail(path + "[0]", "an array of " + shape, &v[0]);
    Eigen::MatrixXd M(r, c);
    for (int i = 0; i < r; ++i) {
      const std::string row_path = path + "[" + std::to_string(i) + "]";
      if (!v[i].is_array() || static_cast<int>(v[i].size()) != c) {
        Fail(row_path, "an array of " + std::to_string(c) + " numbers", &v[i]);
      }
      for (int j = 0; j < c; ++j) M(i, j) = Number(v[i][j], row_path + "[" + std::to_string(j) + "]");
    }
    return M;
  }

  static std::string Join(const std::string& path, const char* key) {
    return path.empty() ? std::string(key) : path + "." + key;
  }
  static std::string Index(const std::string& path, size_t i) {
    return path + "[" + std::to_string(i) + "]";
  }

 private:
  std::string source_;
};

// nlohmann::json reports a number too large for a double ("1e3080") as out_of_range (406), which,
// unlike parse_error, carries no position. Run over the text again after such a failure, this
// handler records where the parser stopped and the token it could not take.
class StopLocator final : public nlohmann::json_sax<Json> {
 public:
  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t, const string_t&) override { return true; }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override { return true; }
  bool key(string_t&) override { return true; }
  bool end_object() override { return true; }
  bool start_array(std::size_t) override { return true; }
  bool end_array() override { return true; }
  bool parse_error(std::size_t position, const std::string& token,
                   const Json::exception&) override {
    stopped = true;
    end = position;
    last_token = token;
    return false;
  }

  bool stopped{false};
  // Characters read when the parser stopped (just past `last_token`).
  std::size_t end{0};
  std::string last_token;
};

// The message for a json::exception other than parse_error thrown while parsing `text`: what
// went wrong and the line and column (1-based) of the token the parser could not take.
std::string DescribeParseFailure(std::string_view text, const Json::exception& e) {
  StopLocator where;
  (void)Json::sax_parse(text.begin(), text.end(), &where);
  std::string what = e.id == 406 ? "number out of range" : std::string(e.what());
  if (where.stopped) {
    const std::size_t end = std::min(text.size(), where.end);
    const std::size_t start = end - std::min(end, where.last_token.size());
    const std::string_view before = text.substr(0, start);
    const std::size_t newline = before.rfind('\n');
    const auto line = 1 + std::count(before.begin(), before.end(), '\n');
    const std::size_t column = newline == std::string_view::npos ? start + 1 : start - newline;
    what += " at line " + std::to_string(line) + ", column " + std::to_string(column);
    if (e.id == 406) {
      what += ": " + where.last_token + " does not fit in a double (largest magnitude 1.8e308)";
    }
  }
  return what;
}

// Deepest nesting of arrays and objects accepted. A trajectory file needs 5 levels (regions[i].A
// rows) and planner statistics a few more (environment::CheckJsonNesting says why a bound).
constexpr int kMaxNesting = 64;

// Whether control points converted from monomial coefficients are the given control points.
bool MonomialFormAgrees(const Eigen::MatrixXd& from_monomial, const Eigen::MatrixXd& bernstein,
                        double* gap) {
  // The two encodings are written from one another; allow for the rounding of the
  // seconds-scaled conversion (condition number of the basis change times duration powers).
  const double scale = 1.0 + bernstein.cwiseAbs().maxCoeff();
  *gap = (from_monomial - bernstein).cwiseAbs().maxCoeff();
  return *gap <= 1e-6 * scale;  // false for a NaN gap
}

// The piece as the writer stores it: control points and, beside them, monomial coefficients in
// seconds (differences of control points over powers of the duration). A reader of the written
// file gets the same polynomial back only if those coefficients are finite and convert back to
// the control points; a very short piece (1e-310 s: one over the duration overflows) or a very
// long one does not. This depends on the control points and the duration alone, so a file the
// writer wrote from an accepted piece passes it again.
bool WritesBack(const Eigen::MatrixXd& bernstein, double duration) {
  const Eigen::MatrixXd monomial =
      PiecewisePolynomial({duration}, {bernstein}).MonomialCoefficients(0);
  if (!monomial.allFinite()) return false;
  Eigen::MatrixXd again;
  try {
    again = PiecewisePolynomial::FromMonomial({duration}, {monomial}).control_points(0);
  } catch (const std::invalid_argument&) {  // the conversion back overflowed
    return false;
  }
  double gap = 0.0;
  return MonomialFormAgrees(again, bernstein, &gap);
}

}  // namespace

std::string FormatTrajectoryJson(const TrajectoryRecord& record) {
  const PiecewisePolynomial& traj = record.trajectory;
  if (traj.empty()) {
    throw std::invalid_argument("trajectory JSON: the trajectory has no pieces, expected at least one");
  }
  if (!record.piece_regions.empty() &&
      static_cast<int>(record.piece_regions.size()) != traj.num_pieces()) {
    throw std::invalid_argument("trajectory JSON: piece_regions has " +
                                std::to_string(record.piece_regions.size()) + " entries, expected " +
                                std::to_string(traj.num_pieces()) + " (one per piece) or none");
  }
  if (!record.planner.is_object()) {
    throw std::invalid_argument("trajectory JSON: planner statistics must be a JSON object, got " +
                                std::string(record.planner.type_name()));
  }
  Json root = Json::object();
  root["format"] = kTrajectoryFormat;
  root["version"] = kTrajectoryFormatVersion;
  root["generator"] = record.generator.empty() ? kDefaultGenerator : record.generator;
  root["units"] = {{"time", "s"}, {"length", "m"}, {"angle", "rad"}};
  if (record.environment) {
    const EnvironmentReference& e = *record.environment;
    Json env = Json::object();
    env["source"] = e.source;
    env["name"] = e.name;
    env["vehicle_radius_m"] = e.vehicle_radius;
    env["start"] = Vec(e.start);
    env["goal"] = Vec(e.goal);
    Json via = Json::array();
    for (const auto& w : e.waypoints) via.push_back(Vec(w));
    env["waypoints"] = std::move(via);
    env["bounds"] = {{"min", Vec(e.bounds.min())}, {"max", Vec(e.bounds.max())}};
    if (!environment::IsDefault(e.load_options)) {
      const environment::LoadOptions& lo = e.load_options;
      env["load_options"] = {{"package_paths", lo.package_paths},
                             {"mesh_scale", lo.mesh_scale},
                             {"decomposition_tolerance_m", lo.decomposition_tolerance},
                             {"voxel_m", lo.voxel_size},
                             {"unknown", environment::ToString(lo.unknown)}};
    }
    root["environment"] = std::move(env);
  }
  Json t = Json::object();
  t["basis"] = "bernstein";
  t["degree"] = traj.degree();
  t["dimension"] = traj.dim();
  Json outputs = Json::array();
  for (int c = 0; c < traj.dim(); ++c) {
    outputs.push_back(c < 4 ? std::string(kOutputNames[c]) : "output" + std::to_string(c));
  }
  t["outputs"] = std::move(outputs);
  t["num_pieces"] = traj.num_pieces();
  t["total_duration_s"] = traj.total_duration();
  Json durations = Json::array();
  for (double d : traj.durations()) durations.push_back(d);
  t["durations_s"] = std::move(durations);
  Json pieces = Json::array();
  for (int j = 0; j < traj.num_pieces(); ++j) {
    Json p = Json::object();
    p["index"] = j;
    p["start_time_s"] = traj.start_time(j);
    p["duration_s"] = traj.duration(j);
    p["region"] = record.piece_regions.empty() ? Json(nullptr) : Json(record.piece_regions[j]);
    p["control_points"] = Matrix(traj.control_points(j));
    p["monomial_coefficients"] = Matrix(traj.MonomialCoefficients(j));
    pieces.push_back(std::move(p));
  }
  t["pieces"] = std::move(pieces);
  root["trajectory"] = std::move(t);
  if (record.certificate) {
    const CertificateRecord& c = *record.certificate;
    root["certificate"] = {{"status", c.status},
                           {"certified", c.certified()},
                           {"min_margin_m", NumberOrNull(c.min_margin)},
                           {"pieces_checked", c.pieces_checked},
                           {"faces_checked", c.faces_checked},
                           {"message", c.message}};
  }
  if (record.limits) {
    const LimitsRecord& l = *record.limits;
    auto limit = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
    root["limits"] = {{"max_speed_m_s", limit(l.max_speed)},
                      {"max_acceleration_m_s2", limit(l.max_acceleration)},
                      {"min_thrust_m_s2", l.min_thrust},
                      {"max_thrust_m_s2", limit(l.max_thrust)},
                      {"max_tilt_rad", limit(l.max_tilt)},
                      {"max_jerk_m_s3", limit(l.max_jerk)},
                      {"max_body_rate_rad_s", limit(l.max_body_rate)},
                      {"binding", l.binding},
                      {"proven", {{"max_speed_m_s", l.proven_max_speed},
                                  {"max_acceleration_m_s2", l.proven_max_acceleration},
                                  {"min_thrust_m_s2", l.proven_min_thrust},
                                  {"max_thrust_m_s2", l.proven_max_thrust},
                                  {"max_tilt_rad", l.proven_max_tilt},
                                  {"max_jerk_m_s3", limit(l.proven_max_jerk)},
                                  {"max_body_rate_rad_s", limit(l.proven_max_body_rate)}}}};
  }
  root["planner"] = record.planner;
  if (!record.regions.empty()) {
    Json regions = Json::array();
    for (size_t i = 0; i < record.regions.size(); ++i) {
      const RegionRecord& r = record.regions[i];
      if (r.A.rows() != r.b.size()) {
        throw std::invalid_argument("trajectory JSON: region " + std::to_string(i) + " has " +
                                    std::to_string(r.A.rows()) + " rows in A but " +
                                    std::to_string(r.b.size()) + " entries in b");
      }
      Json b = Json::array();
      for (int k = 0; k < r.b.size(); ++k) b.push_back(r.b[k]);
      regions.push_back({{"A", Matrix(r.A)},
                         {"b", std::move(b)},
                         {"ellipsoid", {{"C", Matrix(r.C)}, {"d", Vec(r.d)}}},
                         {"seed", Vec(r.seed)},
                         {"seed_kind", r.seed_kind}});
    }
    root["regions"] = std::move(regions);
  }
  return root.dump(2) + "\n";
}

void WriteTrajectoryJson(const std::string& path, const TrajectoryRecord& record) {
  WriteFileAtomically(path, FormatTrajectoryJson(record));
}

TrajectoryRecord ParseTrajectoryJson(std::string_view text, std::string_view source) {
  const std::string file(source);
  environment::CheckJsonNesting(text, file, kMaxNesting);
  Json root;
  try {
    root = Json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    // e.what() reads "[json.exception.parse_error.101] parse error at line L, column C: ...".
    std::string what = e.what();
    const size_t at = what.find("parse error");
    throw std::invalid_argument(file + ": not valid JSON: " +
                                (at == std::string::npos ? what : what.substr(at)));
  } catch (const nlohmann::json::exception& e) {  // out_of_range 406: a number beyond a double
    throw std::invalid_argument(file + ": not valid JSON: " + DescribeParseFailure(text, e));
  }
  const Reader r(file);
  if (!root.is_object()) r.Fail("(top level)", "a JSON object", &root);
  const std::string format = r.String(root, "", "format", kTrajectoryFormat);
  if (format != kTrajectoryFormat) {
    r.Fail("format", std::string("\"") + kTrajectoryFormat + "\"", &root["format"]);
  }
  if (root.contains("version")) {
    const int version = r.Integer(root["version"], "version");
    if (version < 1 || version > kTrajectoryFormatVersion) {
      r.Fail("version", "1 to " + std::to_string(kTrajectoryFormatVersion) +
                            " (a newer clutterfly wrote this file?)",
             &root["version"]);
    }
  }
  TrajectoryRecord record;
  record.generator = r.String(root, "", "generator", "");

  const Json& t = r.Object(root, "", "trajectory");
  const std::string basis = r.String(t, "trajectory", "basis", "bernstein");
  if (basis != "bernstein") r.Fail("trajectory.basis", "\"bernstein\"", &t["basis"]);
  const Json& pieces = r.Field(t, "trajectory", "pieces");
  if (!pieces.is_array() || pieces.empty()) {
    r.Fail("trajectory.pieces", "a non-empty array of pieces", &pieces);
  }
  int degree = -1;
  int dim = -1;
  if (t.contains("degree")) {
    // At most INT_MAX - 1, so that the row count degree + 1 below is an int.
    degree = r.Integer(t["degree"], "trajectory.degree", std::numeric_limits<int>::min(),
                       std::numeric_limits<int>::max() - 1);
    if (degree < 0) r.Fail("trajectory.degree", "a degree >= 0", &t["degree"]);
  }
  if (t.contains("dimension")) {
    dim = r.Integer(t["dimension"], "trajectory.dimension");
    if (dim < 1) r.Fail("trajectory.dimension", "a dimension >= 1", &t["dimension"]);
  }
  std::vector<double> durations;
  std::vector<Eigen::MatrixXd> control_points;
  bool any_region = false;
  std::vector<int> regions;
  for (size_t j = 0; j < pieces.size(); ++j) {
    const std::string path = Reader::Index("trajectory.pieces", j);
    const Json& p = pieces[j];
    if (!p.is_object()) r.Fail(path, "an object", &p);
    const double duration = r.NumberField(p, path, "duration_s");
    if (!(duration > 0.0)) r.Fail(path + ".duration_s", "a positive number of seconds", &p["duration_s"]);
    const int rows = degree >= 0 ? degree + 1 : -1;
    std::optional<Eigen::MatrixXd> bernstein;
    std::optional<Eigen::MatrixXd> monomial;
    if (p.contains("control_points")) {
      bernstein = r.MatrixOf(p["control_points"], path + ".control_points", rows, dim);
    }
    if (p.contains("monomial_coefficients")) {
      monomial = r.MatrixOf(p["monomial_coefficients"], path + ".monomial_coefficients",
                            bernstein ? static_cast<int>(bernstein->rows()) : rows,
                            bernstein ? static_cast<int>(bernstein->cols()) : dim);
    }
    if (!bernstein && !monomial) {
      r.Fail(path + ".control_points", "control points (or monomial_coefficients)", nullptr);
    }
    Eigen::MatrixXd from_monomial;
    if (monomial) {
      try {
        from_monomial =
            PiecewisePolynomial::FromMonomial({duration}, {*monomial}).control_points(0);
      } catch (const std::invalid_argument&) {  // coefficient x duration^k overflowed
        r.Fail(path + ".monomial_coefficients",
               "coefficients whose values over the piece (coefficient x duration_s^k) fit in a "
               "double",
               &p["monomial_coefficients"]);
      }
    }
    if (bernstein && monomial) {
      double gap = 0.0;
      if (!MonomialFormAgrees(from_monomial, *bernstein, &gap)) {
        r.Fail(path + ".monomial_coefficients",
               "the same polynomial as control_points (they differ by " + FormatDouble(gap) + ")",
               &p["monomial_coefficients"]);
      }
    }
    if (!WritesBack(bernstein ? *bernstein : from_monomial, duration)) {
      r.Fail(path + ".duration_s",
             "a duration for which the piece's monomial coefficients in seconds (control points "
             "over powers of the duration, written beside them) are finite and convert back",
             &p["duration_s"]);
    }
    if (degree < 0) degree = static_cast<int>((bernstein ? *bernstein : from_monomial).rows()) - 1;
    if (dim < 0) dim = static_cast<int>((bernstein ? *bernstein : from_monomial).cols());
    durations.push_back(duration);
    control_points.push_back(bernstein ? *bernstein : from_monomial);
    int region = -1;
    if (p.contains("region") && !p["region"].is_null()) {
      region = r.Integer(p["region"], path + ".region");
      any_region = true;
    }
    regions.push_back(region);
  }
  record.trajectory = PiecewisePolynomial(std::move(durations), std::move(control_points));
  if (any_region) record.piece_regions = std::move(regions);

  if (root.contains("environment") && !root["environment"].is_null()) {
    const Json& e = r.Object(root, "", "environment");
    EnvironmentReference env;
    env.source = r.String(e, "environment", "source", "");
    env.name = r.String(e, "environment", "name", env.source);
    env.vehicle_radius = r.NumberField(e, "environment", "vehicle_radius_m");
    env.start = r.Vector3(r.Field(e, "environment", "start"), "environment.start");
    env.goal = r.Vector3(r.Field(e, "environment", "goal"), "environment.goal");
    if (e.contains("waypoints")) {
      const Json& via = e["waypoints"];
      if (!via.is_array()) r.Fail("environment.waypoints", "an array of [x, y, z]", &via);
      for (size_t i = 0; i < via.size(); ++i) {
        env.waypoints.push_back(r.Vector3(via[i], Reader::Index("environment.waypoints", i)));
      }
    }
    const Json& bounds = r.Object(e, "environment", "bounds");
    env.bounds = Eigen::AlignedBox3d(r.Vector3(r.Field(bounds, "environment.bounds", "min"),
                                               "environment.bounds.min"),
                                     r.Vector3(r.Field(bounds, "environment.bounds", "max"),
                                               "environment.bounds.max"));
    if (e.contains("load_options") && !e["load_options"].is_null()) {
      const Json& lo = r.Object(e, "environment", "load_options");
      environment::LoadOptions& o = env.load_options;
      if (lo.contains("package_paths")) {
        const Json& paths = lo["package_paths"];
        if (!paths.is_array()) r.Fail("environment.load_options.package_paths", "an array of strings", &paths);
        for (size_t i = 0; i < paths.size(); ++i) {
          if (!paths[i].is_string()) {
            r.Fail(Reader::Index("environment.load_options.package_paths", i), "a string", &paths[i]);
          }
          o.package_paths.push_back(paths[i].get<std::string>());
        }
      }
      o.mesh_scale = r.OptionalNumber(lo, "environment.load_options", "mesh_scale", o.mesh_scale);
      o.decomposition_tolerance = r.OptionalNumber(lo, "environment.load_options",
                                                   "decomposition_tolerance_m", o.decomposition_tolerance);
      o.voxel_size = r.OptionalNumber(lo, "environment.load_options", "voxel_m", o.voxel_size);
      const std::string unknown = r.String(lo, "environment.load_options", "unknown", "occupied");
      try {
        o.unknown = environment::ParseUnknownSpace(unknown, "environment.load_options.unknown");
        environment::ValidateLoadOptions(o);
      } catch (const std::invalid_argument& error) {
        throw std::invalid_argument(std::string("trajectory JSON: ") + error.what());
      }
    }
    record.environment = std::move(env);
  }
  if (root.contains("certificate") && !root["certificate"].is_null()) {
    const Json& c = r.Object(root, "", "certificate");
    CertificateRecord cert;
    cert.status = r.String(c, "certificate", "status", "not_checked");
    if (cert.status != "certified" && cert.status != "failed" && cert.status != "not_checked") {
      r.Fail("certificate.status", "\"certified\", \"failed\" or \"not_checked\"", &c["status"]);
    }
    cert.min_margin = r.OptionalNumber(c, "certificate", "min_margin_m",
                                       std::numeric_limits<double>::quiet_NaN());
    if (c.contains("pieces_checked")) {
      cert.pieces_checked = r.Integer(c["pieces_checked"], "certificate.pieces_checked");
    }
    if (c.contains("faces_checked")) {
      cert.faces_checked = r.Integer(c["faces_checked"], "certificate.faces_checked");
    }
    cert.message = r.String(c, "certificate", "message", "");
    record.certificate = std::move(cert);
  }
  if (root.contains("limits") && !root["limits"].is_null()) {
    const Json& l = r.Object(root, "", "limits");
    constexpr double kNone = std::numeric_limits<double>::infinity();
    LimitsRecord lim;
    lim.max_speed = r.OptionalNumber(l, "limits", "max_speed_m_s", kNone);
    lim.max_acceleration = r.OptionalNumber(l, "limits", "max_acceleration_m_s2", kNone);
    lim.min_thrust = r.OptionalNumber(l, "limits", "min_thrust_m_s2", 0.0);
    lim.max_thrust = r.OptionalNumber(l, "limits", "max_thrust_m_s2", kNone);
    lim.max_tilt = r.OptionalNumber(l, "limits", "max_tilt_rad", kNone);
    lim.max_jerk = r.OptionalNumber(l, "limits", "max_jerk_m_s3", kNone);
    lim.max_body_rate = r.OptionalNumber(l, "limits", "max_body_rate_rad_s", kNone);
    lim.binding = r.String(l, "limits", "binding", "");
    if (l.contains("proven") && !l["proven"].is_null()) {
      const Json& p = r.Object(l, "limits", "proven");
      lim.proven_max_speed = r.OptionalNumber(p, "limits.proven", "max_speed_m_s", 0.0);
      lim.proven_max_acceleration = r.OptionalNumber(p, "limits.proven", "max_acceleration_m_s2", 0.0);
      lim.proven_min_thrust = r.OptionalNumber(p, "limits.proven", "min_thrust_m_s2", 0.0);
      lim.proven_max_thrust = r.OptionalNumber(p, "limits.proven", "max_thrust_m_s2", 0.0);
      lim.proven_max_tilt = r.OptionalNumber(p, "limits.proven", "max_tilt_rad", 0.0);
      lim.proven_max_jerk = r.OptionalNumber(p, "limits.proven", "max_jerk_m_s3", kNone);
      lim.proven_max_body_rate = r.OptionalNumber(p, "limits.proven", "max_body_rate_rad_s", kNone);
    }
    record.limits = std::move(lim);
  }
  if (root.contains("planner") && !root["planner"].is_null()) {
    record.planner = r.Object(root, "", "planner");
  }
  if (root.contains("regions") && !root["regions"].is_null()) {
    const Json& list = root["regions"];
    if (!list.is_array()) r.Fail("regions", "an array of regions", &list);
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string path = Reader::Index("regions", i);
      const Json& g = list[i];
      if (!g.is_object()) r.Fail(path, "an object", &g);
      RegionRecord region;
      region.A = r.MatrixOf(r.Field(g, path, "A"), path + ".A", -1, 3);
      const Json& b = r.Field(g, path, "b");
      if (!b.is_array() || static_cast<int>(b.size()) != region.A.rows()) {
        r.Fail(path + ".b", "an array of " + std::to_string(region.A.rows()) + " numbers", &b);
      }
      region.b.resize(region.A.rows());
      for (int k = 0; k < region.A.rows(); ++k) region.b[k] = r.Number(b[k], Reader::Index(path + ".b", k));
      if (g.contains("ellipsoid") && !g["ellipsoid"].is_null()) {
        const Json& el = r.Object(g, path, "ellipsoid");
        region.C = r.MatrixOf(r.Field(el, path + ".ellipsoid", "C"), path + ".ellipsoid.C", 3, 3);
        region.d = r.Vector3(r.Field(el, path + ".ellipsoid", "d"), path + ".ellipsoid.d");
      }
      if (g.contains("seed")) region.seed = r.Vector3(g["seed"], path + ".seed");
      region.seed_kind = r.String(g, path, "seed_kind", "");
      record.regions.push_back(std::move(region));
    }
  }
  if (!record.piece_regions.empty() && !record.regions.empty()) {
    for (size_t j = 0; j < record.piece_regions.size(); ++j) {
      const int g = record.piece_regions[j];
      if (g < -1 || g >= static_cast<int>(record.regions.size())) {
        r.Fail(Reader::Index("trajectory.pieces", j) + ".region",
               "a region index in [0, " + std::to_string(record.regions.size()) + ")",
               &pieces[j]["region"]);
      }
    }
  }
  return record;
}

TrajectoryRecord ReadTrajectoryJson(const std::string& path) {
  return ParseTrajectoryJson(ReadFile(path), path);
}

}  // namespace clutterfly::io
