#include "clutterfly/environment/mesh_obstacles.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cstdlib>
#include <cmath>
#include <cstring>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <unordered_map>

#include <zlib.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mesh_plugin.h"
#include "clutterfly/environment/plugin_loader.h"

namespace clutterfly::environment {
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

[[noreturn]] void Fail(const std::string& source, const std::string& problem) {
  throw std::invalid_argument(source + ": " + problem);
}

std::uint32_t Le32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return static_cast<std::uint32_t>(b[at]) | (static_cast<std::uint32_t>(b[at + 1]) << 8) |
         (static_cast<std::uint32_t>(b[at + 2]) << 16) |
         (static_cast<std::uint32_t>(b[at + 3]) << 24);
}
std::uint16_t Le16(const std::vector<std::uint8_t>& b, std::size_t at) {
  return static_cast<std::uint16_t>(b[at] | (b[at + 1] << 8));
}

/** The first 64 KiB of the text of the first *.model entry of a zip archive (3MF's model part),
or "" if there is none or it cannot be read. Reads the central directory, then inflates. */
std::string ThreeMfModelHead(const std::vector<std::uint8_t>& zip) {
  const std::size_t n = zip.size();
  if (n < 22) return "";
  std::size_t eocd = std::string::npos;
  for (std::size_t i = n - 22 + 1; i-- > 0 && n - i <= 22 + 65535;) {
    if (Le32(zip, i) == 0x06054b50u) {
      eocd = i;
      break;
    }
  }
  if (eocd == std::string::npos) return "";
  const std::size_t entries = Le16(zip, eocd + 10);
  std::size_t at = Le32(zip, eocd + 16);
  for (std::size_t e = 0; e < entries; ++e) {
    if (at + 46 > n || Le32(zip, at) != 0x02014b50u) return "";
    const int method = Le16(zip, at + 10);
    const std::size_t compressed = Le32(zip, at + 20);
    const std::size_t name_len = Le16(zip, at + 28);
    const std::size_t extra_len = Le16(zip, at + 30);
    const std::size_t comment_len = Le16(zip, at + 32);
    const std::size_t local = Le32(zip, at + 42);
    if (at + 46 + name_len > n) return "";
    const std::string name(zip.begin() + static_cast<std::ptrdiff_t>(at + 46),
                           zip.begin() + static_cast<std::ptrdiff_t>(at + 46 + name_len));
    at += 46 + name_len + extra_len + comment_len;
    if (Lower(name).size() < 6 || Lower(name).substr(Lower(name).size() - 6) != ".model") continue;
    if (local + 30 > n || Le32(zip, local) != 0x04034b50u) return "";
    const std::size_t data = local + 30 + Le16(zip, local + 26) + Le16(zip, local + 28);
    if (data > n || compressed > n - data) return "";
    const std::size_t limit = 65536;
    if (method == 0) {
      return std::string(zip.begin() + static_cast<std::ptrdiff_t>(data),
                         zip.begin() + static_cast<std::ptrdiff_t>(data + std::min(compressed, limit)));
    }
    if (method != 8) return "";
    std::string out(limit, '\0');
    z_stream z{};
    if (inflateInit2(&z, -MAX_WBITS) != Z_OK) return "";
    z.next_in = const_cast<Bytef*>(zip.data() + data);
    z.avail_in = static_cast<uInt>(compressed);
    z.next_out = reinterpret_cast<Bytef*>(out.data());
    z.avail_out = static_cast<uInt>(limit);
    const int rc = inflate(&z, Z_SYNC_FLUSH);
    const std::size_t produced = limit - z.avail_out;
    inflateEnd(&z);
    if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) return "";
    out.resize(produced);
    return out;
  }
  return "";
}

/** "" if every entry of the zip archive inflates to its size and CRC, else what is wrong. assimp
5.2.5's zip reader aborts (ai_assert) on an entry whose CRC fails (found by fuzz_mesh), so
archives are checked before assimp sees them. */
std::string CheckZip(const std::vector<std::uint8_t>& zip) {
  const std::size_t n = zip.size();
  if (n < 22) return "too short for a zip archive";
  std::size_t eocd = std::string::npos;
  for (std::size_t i = n - 22 + 1; i-- > 0 && n - i <= 22 + 65535;) {
    if (Le32(zip, i) == 0x06054b50u) {
      eocd = i;
      break;
    }
  }
  if (eocd == std::string::npos) return "no end of central directory";
  const std::size_t entries = Le16(zip, eocd + 10);
  std::size_t at = Le32(zip, eocd + 16);
  std::size_t total = 0;
  for (std::size_t e = 0; e < entries; ++e) {
    if (at + 46 > n || Le32(zip, at) != 0x02014b50u) return "a broken central directory";
    const int method = Le16(zip, at + 10);
    const std::uint32_t crc = Le32(zip, at + 16);
    const std::size_t compressed = Le32(zip, at + 20);
    const std::size_t size = Le32(zip, at + 24);
    const std::size_t local = Le32(zip, at + 42);
    at += 46 + Le16(zip, at + 28) + Le16(zip, at + 30) + Le16(zip, at + 32);
    total += size;
    if (total > (std::size_t{1} << 30)) return "more than 1 GiB uncompressed";
    if (local + 30 > n || Le32(zip, local) != 0x04034b50u) return "a broken local header";
    const std::size_t data = local + 30 + Le16(zip, local + 26) + Le16(zip, local + 28);
    if (data > n || compressed > n - data) return "an entry beyond the end of the file";
    std::vector<std::uint8_t> out(size);
    if (method == 0) {
      if (compressed != size) return "a stored entry whose sizes disagree";
      std::copy(zip.begin() + static_cast<std::ptrdiff_t>(data),
                zip.begin() + static_cast<std::ptrdiff_t>(data + size), out.begin());
    } else if (method == 8) {
      z_stream z{};
      if (inflateInit2(&z, -MAX_WBITS) != Z_OK) return "zlib failed";
      z.next_in = const_cast<Bytef*>(zip.data() + data);
      z.avail_in = static_cast<uInt>(compressed);
      z.next_out = out.data();
      z.avail_out = static_cast<uInt>(size);
      const int rc = inflate(&z, Z_FINISH);
      const std::size_t produced = size - z.avail_out;
      inflateEnd(&z);
      if (rc != Z_STREAM_END || produced != size) return "an entry that does not inflate";
    } else {
      return "an entry compressed by method " + std::to_string(method);
    }
    if (crc32(0L, out.data(), static_cast<uInt>(out.size())) != crc) return "an entry whose CRC fails";
  }
  return "";
}

/** Metres per unit of a 3MF file (its <model unit="...">; millimetres when absent). */
double ThreeMfUnit(const std::vector<std::uint8_t>& bytes, const std::string& source) {
  const std::string zip_problem = CheckZip(bytes);
  if (!zip_problem.empty()) Fail(source, "is not a valid 3MF (zip) archive: " + zip_problem);
  const std::string head = ThreeMfModelHead(bytes);
  if (head.empty()) Fail(source, "cannot read the 3MF model part (3D/*.model) to find its unit");
  const std::size_t model = head.find("<model");
  if (model == std::string::npos) Fail(source, "3MF model part has no <model> element");
  const std::size_t close = head.find('>', model);
  const std::string tag = head.substr(model, close == std::string::npos ? 4096 : close - model);
  const std::size_t u = tag.find(" unit=");
  if (u == std::string::npos) return 1e-3;
  const char quote = u + 6 < tag.size() ? tag[u + 6] : '"';
  const std::size_t end = tag.find(quote, u + 7);
  const std::string unit = Lower(tag.substr(u + 7, end == std::string::npos ? 0 : end - u - 7));
  static const std::map<std::string, double> kUnits = {
      {"micron", 1e-6}, {"millimeter", 1e-3}, {"centimeter", 1e-2},
      {"inch", 0.0254}, {"foot", 0.3048},     {"meter", 1.0}};
  const auto it = kUnits.find(unit);
  if (it == kUnits.end()) {
    Fail(source, "3MF unit '" + unit +
                     "' is unknown; expected micron, millimeter, centimeter, inch, foot or meter");
  }
  return it->second;
}

/** Welds points closer than `tol` (grid hashing with the 27 neighbouring cells). */
class Welder {
 public:
  explicit Welder(double tol) : tol_(tol) {}
  int Add(const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = p / tol_;
    const Eigen::Array3d f = q.array().floor();
    const std::array<long long, 3> key = {static_cast<long long>(f[0]),
                                          static_cast<long long>(f[1]),
                                          static_cast<long long>(f[2])};
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(Key({key[0] + dx, key[1] + dy, key[2] + dz}));
          if (it == cells_.end()) continue;
          for (int v : it->second) {
            if ((points_[static_cast<std::size_t>(v)] - p).norm() <= tol_) return v;
          }
        }
      }
    }
    const int id = static_cast<int>(points_.size());
    points_.push_back(p);
    cells_[Key(key)].push_back(id);
    return id;
  }
  const std::vector<Eigen::Vector3d>& points() const { return points_; }

 private:
  static std::string Key(const std::array<long long, 3>& k) {
    return std::to_string(k[0]) + "," + std::to_string(k[1]) + "," + std::to_string(k[2]);
  }
  double tol_;
  std::vector<Eigen::Vector3d> points_;
  std::unordered_map<std::string, std::vector<int>> cells_;
};

struct RawTriangle {
  std::array<Eigen::Vector3d, 3> p;
  int name;
};

// assimp's importer and the scene walk, in the plugin (mesh_plugin.h), opened on the first mesh
// file and kept (plugin_loader.h).
internal::MeshImport Import(const internal::MeshImportRequest& request, const std::string& source) {
  static const internal::PluginEntry plugin =
      internal::OpenPlugin(internal::kMeshPluginFile, internal::kMeshPluginAbiSymbol,
                           internal::MeshPluginAbiStamp(), internal::kMeshPluginImportSymbol,
                           "Mesh files");
  if (plugin.entry == nullptr) Fail(source, plugin.error);
  internal::MeshImport result;
  reinterpret_cast<internal::MeshPluginImportFunction>(plugin.entry)(request, &result);
  return result;
}

[[noreturn]] void FailImport(const std::string& error, const std::string& source,
                             const std::string& extension) {
  // assimp's validation refuses a mesh without faces: for a PLY that is a point cloud.
  if (extension == "ply" && error.find("contains no faces") != std::string::npos) {
    Fail(source, "has no faces; point clouds: see --voxel");
  }
  Fail(source, "cannot read the mesh: " + error);
}

/** assimp 5.2.5's PLY reader never returns on a header without its end_header line (found by
fuzz_mesh): refuse such a header before assimp sees it. */
void CheckPlyHeader(const char* data, std::size_t size, const std::string& source) {
  const std::string head(data, std::min<std::size_t>(size, 65536));
  if (head.rfind("ply", 0) != 0) Fail(source, "is not a PLY file (it does not start with 'ply')");
  if (head.find("end_header") == std::string::npos) {
    Fail(source, "PLY header has no end_header line in its first 64 KiB");
  }
}

/** True if assimp could read the bytes as COLLADA: a .dae, or XML that names <COLLADA> in its
first 64 KiB (assimp falls back to a content check when the extension's reader declines). */
bool LooksLikeCollada(const char* data, std::size_t size, const std::string& extension) {
  if (extension == "dae") return true;
  std::size_t i = 0;
  if (size >= 3 && static_cast<unsigned char>(data[0]) == 0xEF) i = 3;  // UTF-8 byte order mark
  while (i < size && std::isspace(static_cast<unsigned char>(data[i]))) ++i;
  if (i >= size || data[i] != '<') return false;
  return Lower(std::string(data, std::min<std::size_t>(size, 65536))).find("<collada") !=
         std::string::npos;
}

/** assimp 5.2.5's COLLADA reader sizes its arrays by the numbers a file declares, before it
reads the data: a float_array's or Name_array's `count` reserves that many values, a
vertex_weights `count` allocates (and zeroes) that many counts, a <triangles>/<lines>/<polylist>
reserves its point count (3 count, 2 count, the sum of its <vcount>) times its inputs' largest
`offset` + 1 indices, and a <vcount>'s values are summed into a weight count. A file of a few
hundred bytes can so ask for gigabytes (found by fuzz_mesh). In a file assimp reads, each of
those counts is matched by at least as many numbers (one byte each, at least) in the file, so
every one is checked against the file's size here, before assimp sees it: a bounded scan of the
tags (comments, CDATA, processing instructions and DOCTYPE skipped as XML does). A count that is
not plain decimal digits, or a <vcount> with character references, is refused as well (XML
would decode them into numbers this scan does not see). */
void CheckColladaCounts(const char* data, std::size_t size, const std::string& source) {
  const std::string_view text(data, size);
  const std::uint64_t limit = size;
  auto saturating = [](std::uint64_t a, std::uint64_t b) {
    return (b != 0 && a > UINT64_MAX / b) ? UINT64_MAX : a * b;
  };
  std::size_t line = 1;
  std::size_t counted = 0;  // newlines counted up to here
  auto line_at = [&](std::size_t at) {
    for (; counted < at; ++counted) line += text[counted] == '\n' ? 1 : 0;
    return line;
  };
  auto fail = [&](std::size_t at, const std::string& problem) {
    Fail(source, "COLLADA line " + std::to_string(line_at(at)) + ": " + problem);
  };
  auto too_many = [&](std::size_t at, const std::string& what, std::uint64_t n) {
    fail(at, what + " declares " + std::to_string(n) + ", more than the file's " +
                 std::to_string(size) + " bytes can hold (assimp would allocate for it)");
  };
  static const char* const kPrimitives[] = {"triangles", "lines",   "linestrips", "polygons",
                                            "polylist",  "trifans", "tristrips"};
  std::string primitive;          // the primitive element open now, if any
  std::uint64_t primitive_count = 0;
  std::uint64_t max_offset = 0;
  std::uint64_t vcount_sum = 0;
  auto close_primitive = [&](std::size_t at) {
    std::uint64_t points = 0;
    if (primitive == "triangles") points = saturating(3, primitive_count);
    if (primitive == "lines") points = saturating(2, primitive_count);
    if (primitive == "polylist") points = vcount_sum;
    const std::uint64_t indices = saturating(points, max_offset + 1);
    if (indices > limit) too_many(at, "<" + primitive + "> (its count times its inputs)", indices);
    primitive.clear();
  };
  std::size_t at = 0;
  while (true) {
    at = text.find('<', at);
    if (at == std::string_view::npos) break;
    auto skip_to = [&](const char* end_mark) {
      const std::size_t end = text.find(end_mark, at);
      at = end == std::string_view::npos ? text.size() : end + std::strlen(end_mark);
    };
    if (text.compare(at, 4, "<!--") == 0) {
      skip_to("-->");
      continue;
    }
    if (text.compare(at, 9, "<![CDATA[") == 0) {
      skip_to("]]>");
      continue;
    }
    if (text.compare(at, 2, "<?") == 0) {
      skip_to("?>");
      continue;
    }
    if (text.compare(at, 2, "<!") == 0) {  // DOCTYPE, with its internal subset in brackets
      int depth = 0;
      for (++at; at < text.size(); ++at) {
        if (text[at] == '[') ++depth;
        if (text[at] == ']') --depth;
        if (text[at] == '>' && depth <= 0) break;
      }
      continue;
    }
    const std::size_t tag = at;
    const bool closing = at + 1 < text.size() && text[at + 1] == '/';
    at += closing ? 2 : 1;
    const std::size_t name_start = at;
    while (at < text.size() && !std::isspace(static_cast<unsigned char>(text[at])) &&
           text[at] != '>' && text[at] != '/') {
      ++at;
    }
    const std::string name(text.substr(name_start, at - name_start));
    if (closing) {
      if (!primitive.empty() && name == primitive) close_primitive(tag);
      skip_to(">");
      continue;
    }
    // Attributes: name = "value" or name = 'value', up to > or />.
    bool self_closing = false;
    std::uint64_t count = 0;
    std::uint64_t offset = 0;
    while (true) {
      while (at < text.size() && std::isspace(static_cast<unsigned char>(text[at]))) ++at;
      if (at >= text.size()) return;  // a truncated tag: the XML parser refuses it
      if (text[at] == '>') {
        ++at;
        break;
      }
      if (text.compare(at, 2, "/>") == 0) {
        at += 2;
        self_closing = true;
        break;
      }
      const std::size_t key_start = at;
      while (at < text.size() && text[at] != '=' && text[at] != '>' &&
             !std::isspace(static_cast<unsigned char>(text[at]))) {
        ++at;
      }
      const std::string key(text.substr(key_start, at - key_start));
      while (at < text.size() && std::isspace(static_cast<unsigned char>(text[at]))) ++at;
      if (at >= text.size() || text[at] != '=') fail(tag, "<" + name + "> is not well-formed XML");
      ++at;
      while (at < text.size() && std::isspace(static_cast<unsigned char>(text[at]))) ++at;
      if (at >= text.size() || (text[at] != '"' && text[at] != '\'')) {
        fail(tag, "<" + name + "> has an unquoted attribute value");
      }
      const char quote = text[at];
      const std::size_t value_end = text.find(quote, at + 1);
      if (value_end == std::string_view::npos) return;  // unterminated: the parser refuses it
      const std::string_view value = text.substr(at + 1, value_end - at - 1);
      at = value_end + 1;
      if (key != "count" && key != "offset" && key != "stride" && key != "set") continue;
      std::size_t b = 0;
      std::size_t e = value.size();
      while (b < e && std::isspace(static_cast<unsigned char>(value[b]))) ++b;
      while (e > b && std::isspace(static_cast<unsigned char>(value[e - 1]))) --e;
      std::uint64_t n = 0;
      for (std::size_t k = b; k < e; ++k) {
        if (!std::isdigit(static_cast<unsigned char>(value[k]))) {
          fail(tag, "<" + name + "> " + key + "=\"" + std::string(value.substr(0, 32)) +
                        "\" is not a count (plain decimal digits)");
        }
        n = std::min<std::uint64_t>(saturating(n, 10) + static_cast<std::uint64_t>(value[k] - '0'),
                                    UINT64_MAX / 16);
      }
      if (n > limit) too_many(tag, "<" + name + "> " + key, n);
      if (key == "count") count = n;
      if (key == "offset") offset = n;
    }
    bool is_primitive = false;
    for (const char* p : kPrimitives) is_primitive = is_primitive || name == p;
    if (is_primitive) {
      if (!primitive.empty()) close_primitive(tag);
      primitive = name;
      primitive_count = count;
      max_offset = 0;
      vcount_sum = 0;
      if (self_closing) close_primitive(tag);
    } else if (name == "input" && !primitive.empty()) {
      max_offset = std::max(max_offset, offset);
    } else if (name == "vcount" && !self_closing) {
      const std::size_t end = std::min(text.find('<', at), text.size());
      std::uint64_t sum = 0;
      std::uint64_t n = 0;
      for (std::size_t k = at; k <= end; ++k) {
        if (k < end && text[k] == '&') fail(tag, "<vcount> has a character reference");
        if (k < end && std::isdigit(static_cast<unsigned char>(text[k]))) {
          n = std::min<std::uint64_t>(saturating(n, 10) + static_cast<std::uint64_t>(text[k] - '0'),
                                      UINT64_MAX / 16);
        } else {
          sum = std::min<std::uint64_t>(sum + n, UINT64_MAX / 16);
          n = 0;
        }
      }
      if (sum > limit) too_many(tag, "<vcount> (the sum of its values)", sum);
      if (!primitive.empty()) vcount_sum = sum;
      at = end;
    } else if ((name == "p" || name == "h") && !self_closing) {
      // Index lists (<p>, and <h> of polygons with holes): unsigned decimal integers between XML
      // white space. assimp's number reader does not stop at other bytes (found by fuzz_mesh:
      // four bytes 0xf5 0xff 0xff 0xff in a <p> made it allocate past 11 GB), so anything else
      // is refused here.
      const std::size_t end = std::min(text.find('<', at), text.size());
      for (std::size_t k = at; k < end; ++k) {
        const unsigned char c = static_cast<unsigned char>(text[k]);
        if (!std::isdigit(c) && c != ' ' && c != '\t' && c != '\n' && c != '\r') {
          char hex[8];
          std::snprintf(hex, sizeof(hex), "0x%02x", c);
          fail(tag, "<" + std::string(name) + "> holds a byte that is not a digit or white space (" +
                        hex + "); expected unsigned integers (indices)");
        }
      }
      at = end;
    }
  }
  if (!primitive.empty()) close_primitive(text.size());
}

MeshFile FromScene(internal::MeshImport scene, const std::string& source, const std::string& extension,
                   double unit_scale) {
  if (!scene.ok) FailImport(scene.importer_error, source, extension);
  if (scene.failure) Fail(source, *scene.failure);
  const std::string format = Lower(scene.format);
  const bool y_up = format.find("collada") != std::string::npos ||
                    format.find("gltf") != std::string::npos || extension == "dae" ||
                    extension == "gltf" || extension == "glb";
  MeshFile file;
  file.names = std::move(scene.names);
  std::vector<RawTriangle> raw;
  raw.reserve(scene.triangles.size());
  for (const internal::MeshImportTriangle& t : scene.triangles) {
    RawTriangle r;
    r.name = t.name;
    for (std::size_t k = 0; k < 3; ++k) r.p[k] = Eigen::Vector3d(t.p[k][0], t.p[k][1], t.p[k][2]);
    raw.push_back(r);
  }
  const long long faces = scene.faces;
  if (raw.empty()) {
    if (faces == 0 && (extension == "ply" || format.find("stanford") != std::string::npos)) {
      Fail(source, "has no faces; point clouds: see --voxel");
    }
    Fail(source, "has no triangle (an empty mesh, or points and lines only); expected a closed "
                 "triangle mesh");
  }
  Eigen::AlignedBox3d box;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    for (Eigen::Vector3d& p : raw[i].p) {
      if (y_up) p = Eigen::Vector3d(p.x(), -p.z(), p.y());
      p *= unit_scale;
      if (!p.allFinite()) {
        Fail(source, "triangle " + std::to_string(i) + " has a vertex that is not finite (" +
                         std::to_string(p.x()) + ", " + std::to_string(p.y()) + ", " +
                         std::to_string(p.z()) + "); expected finite coordinates");
      }
      // Found by fuzz_mesh (a glTF with vertices near 1e22 to 1e30): so far out, the inflation
      // and region growth broke their invariants (internal errors, exit 1).
      if (p.cwiseAbs().maxCoeff() > kMaxMeshCoordinate) {
        std::ostringstream where;
        where << "triangle " << i << " has a vertex at (" << p.x() << ", " << p.y() << ", "
              << p.z() << "), farther than " << kMaxMeshCoordinate
              << " m from the origin in some axis; expected coordinates in metres (see --mesh-scale)";
        Fail(source, where.str());
      }
      box.extend(p);
    }
  }
  const double size = box.diagonal().norm();
  if (!(size > 0.0) || !std::isfinite(size)) Fail(source, "all vertices coincide; expected a solid");
  Welder welder(1e-9 * size);
  for (const RawTriangle& t : raw) {
    Eigen::Vector3i ids;
    for (int k = 0; k < 3; ++k) ids[k] = welder.Add(t.p[static_cast<std::size_t>(k)]);
    if (ids[0] == ids[1] || ids[1] == ids[2] || ids[0] == ids[2]) continue;
    file.mesh.triangles.push_back(ids);
    file.triangle_name.push_back(t.name);
  }
  if (file.mesh.triangles.empty()) Fail(source, "every triangle is degenerate; expected a solid");
  file.mesh.vertices.resize(3, static_cast<Eigen::Index>(welder.points().size()));
  for (std::size_t i = 0; i < welder.points().size(); ++i) {
    file.mesh.vertices.col(static_cast<Eigen::Index>(i)) = welder.points()[i];
  }
  return file;
}

double CheckedScale(double mesh_scale, const std::string& source) {
  if (!(mesh_scale > 0.0) || !std::isfinite(mesh_scale)) {
    Fail(source, "mesh scale " + std::to_string(mesh_scale) + " is not a number > 0");
  }
  return mesh_scale;
}

bool HasOwnUnit(const std::string& extension) {
  return extension == "dae" || extension == "gltf" || extension == "glb" || extension == "3mf";
}

std::string ExtensionOf(const std::string& path) {
  std::string e = Lower(std::filesystem::path(path).extension().string());
  return e.empty() ? e : e.substr(1);
}

}  // namespace

MeshFile ReadMeshFile(const std::string& path, double mesh_scale) {
  CheckedScale(mesh_scale, path);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    Fail(path, std::filesystem::exists(path, ec) ? "is not a regular file" : "no such file");
  }
  const std::string extension = ExtensionOf(path);
  double unit = HasOwnUnit(extension) ? 1.0 : mesh_scale;
  if (extension == "3mf") {
    std::ifstream in(path, std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                          std::istreambuf_iterator<char>());
    unit = ThreeMfUnit(bytes, path);
  }
  if (extension == "ply") {
    std::ifstream in(path, std::ios::binary);
    std::string head(65536, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    CheckPlyHeader(head.data(), static_cast<std::size_t>(in.gcount()), path);
  }
  if (extension != "3mf") {
    std::ifstream in(path, std::ios::binary);
    std::string head(65536, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    if (LooksLikeCollada(head.data(), static_cast<std::size_t>(in.gcount()), extension)) {
      in.clear();
      in.seekg(0);
      const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      CheckColladaCounts(bytes.data(), bytes.size(), path);
    }
  }
  internal::MeshImportRequest request;
  request.path = path;
  return FromScene(Import(request, path), path, extension, unit);
}

MeshFile ReadMeshBuffer(const std::uint8_t* data, std::size_t size, const std::string& extension,
                        const std::string& source_name, double mesh_scale) {
  CheckedScale(mesh_scale, source_name);
  const std::string ext = Lower(extension);
  if (size == 0) Fail(source_name, "is empty");
  double unit = HasOwnUnit(ext) ? 1.0 : mesh_scale;
  if (ext == "3mf") unit = ThreeMfUnit(std::vector<std::uint8_t>(data, data + size), source_name);
  if (ext == "ply") CheckPlyHeader(reinterpret_cast<const char*>(data), size, source_name);
  if (ext != "3mf" && LooksLikeCollada(reinterpret_cast<const char*>(data), size, ext)) {
    CheckColladaCounts(reinterpret_cast<const char*>(data), size, source_name);
  }
  internal::MeshImportRequest request;
  request.data = data;
  request.size = size;
  request.extension = ext;
  return FromScene(Import(request, source_name), source_name, ext, unit);
}

std::vector<Obstacle> MeshToObstacles(const std::string& name, const geometry::TriangleMesh& mesh,
                                      const std::string& source_name, const LoadOptions& options,
                                      MeshDecompositionStats* stats) {
  geometry::ConvexDecompositionOptions decomposition;
  decomposition.tolerance = options.decomposition_tolerance;
  std::vector<Eigen::Matrix3Xd> pieces;
  MeshDecompositionStats local;
  const std::vector<geometry::TriangleMesh> components = geometry::ConnectedComponents(mesh);
  int open = 0;
  for (const geometry::TriangleMesh& component : components) {
    open += geometry::CountOpenEdges(component);
  }
  if (open > 0) {
    Fail(source_name, "mesh '" + name + "' is not closed: " + std::to_string(open) +
                          " open edges (edges of an odd number of triangles); expected closed "
                          "surfaces (solids) only");
  }
  for (const std::vector<int>& group : geometry::GroupIntoSolids(components)) {
    std::vector<const geometry::TriangleMesh*> surfaces;
    for (int c : group) surfaces.push_back(&components[static_cast<std::size_t>(c)]);
    const geometry::TriangleMesh solid = geometry::MergeMeshes(surfaces);
    geometry::ConvexDecomposition d;
    try {
      d = geometry::DecomposeConvex(solid, decomposition);
    } catch (const std::invalid_argument& e) {
      Fail(source_name, "mesh '" + name + "': " + e.what());
    }
    ++local.components;
    local.max_excess = std::max(local.max_excess, d.max_excess);
    local.capped_components += d.capped ? 1 : 0;
    for (Eigen::Matrix3Xd& p : d.pieces) pieces.push_back(std::move(p));
  }
  local.pieces = static_cast<int>(pieces.size());
  if (stats != nullptr) *stats = local;
  std::vector<Obstacle> obstacles;
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    const std::string piece_name = pieces.size() == 1 ? name : name + "_" + std::to_string(k);
    try {
      obstacles.push_back(MakeObstacle(piece_name, pieces[k]));
    } catch (const std::invalid_argument& e) {
      Fail(source_name, e.what());
    }
  }
  return obstacles;
}

std::vector<Obstacle> LoadMeshObstacles(const std::string& name, const std::string& path,
                                        const Eigen::Isometry3d& pose,
                                        const Eigen::Vector3d& scale, const LoadOptions& options) {
  if (!scale.allFinite() || !(scale.array() > 0.0).all()) {
    throw std::invalid_argument("obstacle '" + name + "': mesh scale entries must be > 0");
  }
  try {
    MeshFile file = ReadMeshFile(path, options.mesh_scale);
    Eigen::Matrix3Xd& v = file.mesh.vertices;
    for (Eigen::Index j = 0; j < v.cols(); ++j) v.col(j) = pose * v.col(j).cwiseProduct(scale);
    return MeshToObstacles(name, file.mesh, path, options);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("obstacle '" + name + "': " + e.what());
  }
}

bool IsMeshExtension(const std::string& extension) {
  static const char* const kExtensions[] = {".obj", ".dae", ".ply", ".gltf", ".glb",
                                            ".stl", ".3mf", ".off", ".fbx"};
  const std::string e = Lower(extension);
  return std::any_of(std::begin(kExtensions), std::end(kExtensions),
                     [&](const char* k) { return e == k; });
}

Environment LoadMeshEnvironment(const std::string& path, const LoadOptions& options) {
  ValidateLoadOptions(options);
  const MeshFile file = ReadMeshFile(path, options.mesh_scale);
  Environment env;
  env.name = path;
  env.load_options = options;
  std::vector<int> first;
  const std::vector<geometry::TriangleMesh> components =
      geometry::ConnectedComponents(file.mesh, &first);
  std::map<std::string, int> used;
  for (const std::vector<int>& group : geometry::GroupIntoSolids(components)) {
    std::vector<const geometry::TriangleMesh*> surfaces;
    for (int c : group) surfaces.push_back(&components[static_cast<std::size_t>(c)]);
    const std::size_t c = static_cast<std::size_t>(group.front());
    const int name_index = file.triangle_name[static_cast<std::size_t>(first[c])];
    std::string base = file.names[static_cast<std::size_t>(name_index)];
    for (char& ch : base) {
      if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-') ch = '_';
    }
    if (base.empty()) base = "mesh" + std::to_string(name_index);
    const int n = used[base]++;
    if (n > 0) base += "-" + std::to_string(n);
    for (Obstacle& o : MeshToObstacles(base, geometry::MergeMeshes(surfaces), path, options)) {
      env.obstacles.push_back(std::move(o));
    }
  }
  FillMissionDefaults(&env, false, false, false, false);
  return env;
}

}  // namespace clutterfly::environment
