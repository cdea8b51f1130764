// PCD and PLY point-cloud readers, LZF, and voxelization (point_cloud.h).

#include "clutterfly/environment/point_cloud.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace clutterfly::environment {
namespace {

[[noreturn]] void Fail(const std::string& source, const std::string& what) {
  throw std::invalid_argument(source + ": " + what);
}

std::string ReadWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, "cannot open the file");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (in.bad()) Fail(path, "read error");
  return bytes.str();
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::vector<std::string> Tokens(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  std::string t;
  while (in >> t) out.push_back(t);
  return out;
}

// Next line from `bytes` at `*pos` (without '\n' or a trailing '\r'); false at the end.
bool NextLine(const std::string& bytes, std::size_t* pos, std::string* line) {
  if (*pos >= bytes.size()) return false;
  std::size_t end = bytes.find('\n', *pos);
  const std::size_t stop = end == std::string::npos ? bytes.size() : end;
  *line = bytes.substr(*pos, stop - *pos);
  if (!line->empty() && line->back() == '\r') line->pop_back();
  *pos = end == std::string::npos ? bytes.size() : end + 1;
  return true;
}

std::int64_t ParseCount(const std::string& source, const std::string& what, const std::string& t) {
  if (t.empty() || t.size() > 18 || !std::all_of(t.begin(), t.end(), [](unsigned char c) {
        return std::isdigit(c) != 0;
      })) {
    Fail(source, what + " is '" + t + "'; expected a whole number >= 0");
  }
  return std::stoll(t);
}

// A scalar of a binary record: kind 'F' (float), 'I' (signed) or 'U' (unsigned), size 1/2/4/8.
struct Scalar {
  char kind{'F'};
  int size{4};
};

double ReadScalar(const unsigned char* p, Scalar s, bool big_endian) {
  unsigned char b[8];
  for (int i = 0; i < s.size; ++i) b[i] = big_endian ? p[s.size - 1 - i] : p[i];
  switch (s.kind) {
    case 'F':
      if (s.size == 4) {
        float f;
        std::memcpy(&f, b, 4);
        return f;
      } else {
        double d;
        std::memcpy(&d, b, 8);
        return d;
      }
    case 'I':
      switch (s.size) {
        case 1: { std::int8_t v; std::memcpy(&v, b, 1); return v; }
        case 2: { std::int16_t v; std::memcpy(&v, b, 2); return v; }
        case 4: { std::int32_t v; std::memcpy(&v, b, 4); return v; }
        default: { std::int64_t v; std::memcpy(&v, b, 8); return static_cast<double>(v); }
      }
    default:
      switch (s.size) {
        case 1: return b[0];
        case 2: { std::uint16_t v; std::memcpy(&v, b, 2); return v; }
        case 4: { std::uint32_t v; std::memcpy(&v, b, 4); return v; }
        default: { std::uint64_t v; std::memcpy(&v, b, 8); return static_cast<double>(v); }
      }
  }
}

bool ValidScalar(Scalar s) {
  if (s.kind == 'F') return s.size == 4 || s.size == 8;
  return (s.kind == 'I' || s.kind == 'U') &&
         (s.size == 1 || s.size == 2 || s.size == 4 || s.size == 8);
}

void CheckFinitePoint(const std::string& source, std::int64_t index, const Eigen::Vector3d& p) {
  static const char* const kAxis[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(p[k])) {
      std::ostringstream message;
      message << "point " << index << ": " << kAxis[k] << " is " << p[k]
              << "; expected a finite coordinate";
      Fail(source, message.str());
    }
  }
}

double ParseAsciiNumber(const std::string& source, std::int64_t index, const std::string& t) {
  const char* begin = t.c_str();
  char* end = nullptr;
  const double v = std::strtod(begin, &end);
  if (end == begin || *end != '\0') {
    Fail(source, "point " + std::to_string(index) + ": '" + t + "' is not a number");
  }
  return v;
}

}  // namespace

std::string LzfDecompress(const std::string& compressed, std::size_t expected_size) {
  std::string out(expected_size, '\0');
  const auto* in = reinterpret_cast<const unsigned char*>(compressed.data());
  const std::size_t n = compressed.size();
  std::size_t ip = 0;
  std::size_t op = 0;
  while (ip < n) {
    const unsigned ctrl = in[ip++];
    if (ctrl < 32) {  // a literal run of ctrl + 1 bytes
      const std::size_t len = ctrl + 1;
      if (ip + len > n) throw std::invalid_argument("LZF: a literal run past the end of the input");
      if (op + len > expected_size) {
        throw std::invalid_argument("LZF: the data decompresses to more than the stated size");
      }
      std::memcpy(&out[op], in + ip, len);
      ip += len;
      op += len;
    } else {  // a back reference: length (ctrl >> 5) + 2, distance ((ctrl & 31) << 8) + next + 1
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= n) throw std::invalid_argument("LZF: a back reference cut off");
        len += in[ip++];
      }
      len += 2;
      if (ip >= n) throw std::invalid_argument("LZF: a back reference cut off");
      const std::size_t distance = ((ctrl & 31u) << 8) + in[ip++] + 1;
      if (distance > op) throw std::invalid_argument("LZF: a back reference before the start");
      if (op + len > expected_size) {
        throw std::invalid_argument("LZF: the data decompresses to more than the stated size");
      }
      for (std::size_t c = 0; c < len; ++c, ++op) out[op] = out[op - distance];  // may overlap
    }
  }
  if (op != expected_size) {
    throw std::invalid_argument("LZF: the data decompresses to " + std::to_string(op) +
                                " bytes; the header says " + std::to_string(expected_size));
  }
  return out;
}

// ---------------------------------------------------------------------------------------- PCD

Eigen::Matrix3Xd ParsePcdPoints(const std::string& bytes, const std::string& source) {
  struct Field {
    std::string name;
    Scalar scalar;
    std::int64_t count{1};
  };
  std::vector<std::string> names;
  std::vector<std::string> sizes;
  std::vector<std::string> types;
  std::vector<std::string> counts;
  std::int64_t width = -1;
  std::int64_t height = 1;
  std::int64_t points = -1;
  std::string data;
  std::size_t pos = 0;
  std::string line;
  int line_number = 0;
  while (data.empty()) {
    if (!NextLine(bytes, &pos, &line)) Fail(source, "the header ends before its DATA line");
    ++line_number;
    if (line_number > 1000) Fail(source, "no DATA line in the first 1000 header lines");
    const std::vector<std::string> t = Tokens(line);
    if (t.empty() || t[0][0] == '#') continue;
    const std::string key = t[0];
    const std::vector<std::string> rest(t.begin() + 1, t.end());
    auto one = [&]() -> const std::string& {
      if (rest.size() != 1) Fail(source, "header line " + std::to_string(line_number) + ": " +
                                             key + " takes one value");
      return rest[0];
    };
    if (key == "VERSION" || key == "VIEWPOINT") {
      continue;
    } else if (key == "FIELDS" || key == "COLUMNS") {
      names = rest;
    } else if (key == "SIZE") {
      sizes = rest;
    } else if (key == "TYPE") {
      types = rest;
    } else if (key == "COUNT") {
      counts = rest;
    } else if (key == "WIDTH") {
      width = ParseCount(source, "WIDTH", one());
    } else if (key == "HEIGHT") {
      height = ParseCount(source, "HEIGHT", one());
    } else if (key == "POINTS") {
      points = ParseCount(source, "POINTS", one());
    } else if (key == "DATA") {
      data = Lower(one());
      if (data != "ascii" && data != "binary" && data != "binary_compressed") {
        Fail(source, "DATA is '" + one() + "'; expected ascii, binary or binary_compressed");
      }
    } else {
      Fail(source, "header line " + std::to_string(line_number) + ": unknown key '" + key +
                       "'; not a PCD file?");
    }
  }
  if (names.empty()) Fail(source, "no FIELDS line in the header");
  const bool ascii = data == "ascii";
  if (sizes.size() != names.size() || types.size() != names.size()) {
    if (!ascii || !sizes.empty() || !types.empty()) {
      Fail(source, "FIELDS names " + std::to_string(names.size()) + " fields but SIZE has " +
                       std::to_string(sizes.size()) + " and TYPE " + std::to_string(types.size()));
    }
  }
  if (!counts.empty() && counts.size() != names.size()) {
    Fail(source, "COUNT has " + std::to_string(counts.size()) + " entries for " +
                     std::to_string(names.size()) + " fields");
  }
  if (width < 0 && points < 0) Fail(source, "neither WIDTH nor POINTS in the header");
  if (width < 0) width = points;
  if (width > 0 && height > 0 && width > std::numeric_limits<std::int64_t>::max() / height) {
    Fail(source, "WIDTH x HEIGHT overflows");
  }
  if (points < 0) points = width * height;
  if (height < 1 && points > 0) Fail(source, "HEIGHT is 0");
  if (points != width * height) {
    Fail(source, "POINTS is " + std::to_string(points) + " but WIDTH x HEIGHT is " +
                     std::to_string(width * height));
  }
  std::vector<Field> fields(names.size());
  std::int64_t record = 0;   // bytes per point
  std::int64_t values = 0;   // numbers per point (ASCII)
  int axis_field[3] = {-1, -1, -1};
  std::int64_t axis_offset[3] = {0, 0, 0};  // byte offset in a record; value index for ASCII
  std::int64_t axis_value[3] = {0, 0, 0};
  for (std::size_t f = 0; f < names.size(); ++f) {
    fields[f].name = names[f];
    if (!sizes.empty()) {
      const std::int64_t size = ParseCount(source, "SIZE of '" + names[f] + "'", sizes[f]);
      if (types[f].size() != 1) Fail(source, "TYPE of '" + names[f] + "' is '" + types[f] + "'");
      fields[f].scalar = Scalar{types[f][0], static_cast<int>(std::min<std::int64_t>(size, 99))};
      if (!ValidScalar(fields[f].scalar)) {
        Fail(source, "field '" + names[f] + "': TYPE " + types[f] + " SIZE " + sizes[f] +
                         "; expected F 4/8, I or U 1/2/4/8");
      }
    }
    if (!counts.empty()) fields[f].count = ParseCount(source, "COUNT of '" + names[f] + "'", counts[f]);
    if (fields[f].count > 1 << 20) Fail(source, "COUNT of '" + names[f] + "' is too large");
    for (int k = 0; k < 3; ++k) {
      if (names[f] == std::string(1, static_cast<char>('x' + k))) {
        if (axis_field[k] >= 0) Fail(source, "two fields named '" + names[f] + "'");
        if (fields[f].count != 1) Fail(source, "field '" + names[f] + "' has COUNT != 1");
        axis_field[k] = static_cast<int>(f);
        axis_offset[k] = record;
        axis_value[k] = values;
      }
    }
    record += fields[f].scalar.size * fields[f].count;
    values += fields[f].count;
  }
  for (int k = 0; k < 3; ++k) {
    if (axis_field[k] < 0) {
      Fail(source, std::string("no field '") + static_cast<char>('x' + k) + "' (FIELDS: " +
                       [&] {
                         std::string s;
                         for (const std::string& n : names) s += (s.empty() ? "" : " ") + n;
                         return s;
                       }() + ")");
    }
  }
  const bool organized = height > 1;
  // The points go straight into the result, sized once (below): binary data holds POINTS records
  // (checked before any is read), an ASCII point takes at least 2 bytes per number. Growing a
  // vector and copying it out held up to 2.5 times the points' memory at once.
  Eigen::Matrix3Xd result;
  Eigen::Index used = 0;
  auto add = [&](std::int64_t index, const Eigen::Vector3d& p) {
    if (organized && std::isnan(p.x()) && std::isnan(p.y()) && std::isnan(p.z())) return;
    CheckFinitePoint(source, index, p);
    if (used == result.cols()) result.conservativeResize(3, std::max<Eigen::Index>(16, 2 * used));
    result.col(used++) = p;
  };
  if (ascii) {
    // Each point is one line of `values` numbers.
    const std::int64_t room =
        static_cast<std::int64_t>((bytes.size() - pos) / (2 * std::max<std::int64_t>(values, 1)) + 1);
    result.resize(3, static_cast<Eigen::Index>(std::max<std::int64_t>(0, std::min(points, room))));
    std::int64_t index = 0;
    while (index < points) {
      if (!NextLine(bytes, &pos, &line)) {
        Fail(source, "the data ends after " + std::to_string(index) + " of " +
                         std::to_string(points) + " points");
      }
      const std::vector<std::string> t = Tokens(line);
      if (t.empty()) continue;
      if (static_cast<std::int64_t>(t.size()) != values) {
        Fail(source, "point " + std::to_string(index) + ": " + std::to_string(t.size()) +
                         " numbers; the header's fields give " + std::to_string(values));
      }
      Eigen::Vector3d p;
      for (int k = 0; k < 3; ++k) p[k] = ParseAsciiNumber(source, index, t[static_cast<std::size_t>(axis_value[k])]);
      add(index, p);
      ++index;
    }
  } else {
    if (record <= 0 && points > 0) Fail(source, "the fields have no bytes");
    if (record > 0 && points > std::numeric_limits<std::int64_t>::max() / record) {
      Fail(source, "POINTS x record size overflows");
    }
    const std::int64_t total = points * record;
    std::string block;
    const unsigned char* base = nullptr;
    const std::size_t available = bytes.size() - pos;
    if (data == "binary") {
      if (static_cast<std::uint64_t>(total) > available) {
        Fail(source, "truncated: the data holds " + std::to_string(available) + " bytes; " +
                         std::to_string(points) + " points of " + std::to_string(record) +
                         " bytes need " + std::to_string(total));
      }
      base = reinterpret_cast<const unsigned char*>(bytes.data()) + pos;
    } else {
      if (available < 8) Fail(source, "truncated: no compressed sizes after DATA");
      std::uint32_t sizes2[2];
      std::memcpy(sizes2, bytes.data() + pos, 8);
      if (sizes2[1] != static_cast<std::uint64_t>(total)) {
        Fail(source, "binary_compressed: the uncompressed size is " + std::to_string(sizes2[1]) +
                         " bytes; " + std::to_string(points) + " points of " +
                         std::to_string(record) + " bytes need " + std::to_string(total));
      }
      if (sizes2[0] > available - 8) {
        Fail(source, "truncated: the compressed data is " + std::to_string(sizes2[0]) +
                         " bytes, the file holds " + std::to_string(available - 8));
      }
      try {
        block = LzfDecompress(bytes.substr(pos + 8, sizes2[0]), sizes2[1]);
      } catch (const std::invalid_argument& e) {
        Fail(source, std::string("binary_compressed: ") + e.what());
      }
      base = reinterpret_cast<const unsigned char*>(block.data());
    }
    result.resize(3, static_cast<Eigen::Index>(std::max<std::int64_t>(0, points)));
    for (std::int64_t i = 0; i < points; ++i) {
      Eigen::Vector3d p;
      for (int k = 0; k < 3; ++k) {
        const Scalar s = fields[static_cast<std::size_t>(axis_field[k])].scalar;
        // binary: records one after the other; binary_compressed: field by field.
        const std::int64_t offset =
            data == "binary" ? i * record + axis_offset[k] : axis_offset[k] * points + i * s.size;
        p[k] = ReadScalar(base + offset, s, false);
      }
      add(i, p);
    }
  }
  if (used != result.cols()) result.conservativeResize(3, used);
  return result;
}

Eigen::Matrix3Xd ReadPcdPoints(const std::string& path) {
  return ParsePcdPoints(ReadWholeFile(path), path);
}

// ---------------------------------------------------------------------------------------- PLY

namespace {

struct PlyProperty {
  std::string name;
  Scalar scalar;
  bool is_list{false};
  Scalar count_scalar;
};

struct PlyElement {
  std::string name;
  std::int64_t count{0};
  std::vector<PlyProperty> properties;
};

struct PlyHeader {
  enum Format { kAscii, kLittle, kBig } format{kAscii};
  std::vector<PlyElement> elements;
  std::size_t data_start{0};
};

bool PlyScalar(const std::string& type, Scalar* s) {
  static const struct {
    const char* name;
    Scalar scalar;
  } kTypes[] = {{"char", {'I', 1}},    {"int8", {'I', 1}},    {"uchar", {'U', 1}},
                {"uint8", {'U', 1}},   {"short", {'I', 2}},   {"int16", {'I', 2}},
                {"ushort", {'U', 2}},  {"uint16", {'U', 2}},  {"int", {'I', 4}},
                {"int32", {'I', 4}},   {"uint", {'U', 4}},    {"uint32", {'U', 4}},
                {"float", {'F', 4}},   {"float32", {'F', 4}}, {"double", {'F', 8}},
                {"float64", {'F', 8}}};
  for (const auto& t : kTypes) {
    if (type == t.name) {
      *s = t.scalar;
      return true;
    }
  }
  return false;
}

PlyHeader ParsePlyHeader(const std::string& bytes, const std::string& source) {
  PlyHeader header;
  std::size_t pos = 0;
  std::string line;
  if (!NextLine(bytes, &pos, &line) || line != "ply") Fail(source, "not a PLY file (no 'ply' line)");
  bool has_format = false;
  for (int n = 2;; ++n) {
    if (n > 10000) Fail(source, "no end_header in the first 10000 lines");
    if (!NextLine(bytes, &pos, &line)) Fail(source, "the header ends before end_header");
    const std::vector<std::string> t = Tokens(line);
    if (t.empty()) continue;
    const std::string where = "header line " + std::to_string(n) + ": ";
    if (t[0] == "comment" || t[0] == "obj_info") continue;
    if (t[0] == "end_header") break;
    if (t[0] == "format") {
      if (t.size() != 3) Fail(source, where + "expected 'format TYPE 1.0'");
      if (t[1] == "ascii") header.format = PlyHeader::kAscii;
      else if (t[1] == "binary_little_endian") header.format = PlyHeader::kLittle;
      else if (t[1] == "binary_big_endian") header.format = PlyHeader::kBig;
      else Fail(source, where + "format '" + t[1] + "'; expected ascii, binary_little_endian or binary_big_endian");
      has_format = true;
    } else if (t[0] == "element") {
      if (t.size() != 3) Fail(source, where + "expected 'element NAME COUNT'");
      header.elements.push_back(PlyElement{t[1], ParseCount(source, where + "element count", t[2]), {}});
    } else if (t[0] == "property") {
      if (header.elements.empty()) Fail(source, where + "a property before any element");
      PlyProperty p;
      if (t.size() == 5 && t[1] == "list") {
        p.is_list = true;
        if (!PlyScalar(t[2], &p.count_scalar) || p.count_scalar.kind == 'F' ||
            !PlyScalar(t[3], &p.scalar)) {
          Fail(source, where + "list types '" + t[2] + " " + t[3] + "'");
        }
        p.name = t[4];
      } else if (t.size() == 3) {
        if (!PlyScalar(t[1], &p.scalar)) Fail(source, where + "unknown type '" + t[1] + "'");
        p.name = t[2];
      } else {
        Fail(source, where + "expected 'property TYPE NAME' or 'property list COUNT TYPE NAME'");
      }
      header.elements.back().properties.push_back(p);
    } else {
      Fail(source, where + "unknown keyword '" + t[0] + "'");
    }
  }
  if (!has_format) Fail(source, "no format line in the header");
  header.data_start = pos;
  return header;
}

std::int64_t PlyFaceCount(const PlyHeader& header) {
  std::int64_t faces = 0;
  for (const PlyElement& e : header.elements) {
    if (e.name == "face" || e.name == "tristrips") faces += e.count;
  }
  return faces;
}

}  // namespace

Eigen::Matrix3Xd ParsePlyPoints(const std::string& bytes, const std::string& source) {
  const PlyHeader header = ParsePlyHeader(bytes, source);
  if (const std::int64_t faces = PlyFaceCount(header); faces > 0) {
    Fail(source, "has " + std::to_string(faces) + " faces: a mesh, not a point cloud");
  }
  std::size_t vertex_element = header.elements.size();
  for (std::size_t e = 0; e < header.elements.size(); ++e) {
    if (header.elements[e].name == "vertex") vertex_element = e;
  }
  if (vertex_element == header.elements.size()) Fail(source, "no vertex element");
  int axis_property[3] = {-1, -1, -1};
  const PlyElement& vertex = header.elements[vertex_element];
  for (std::size_t p = 0; p < vertex.properties.size(); ++p) {
    for (int k = 0; k < 3; ++k) {
      if (vertex.properties[p].name == std::string(1, static_cast<char>('x' + k))) {
        if (vertex.properties[p].is_list) Fail(source, "vertex property '" + vertex.properties[p].name + "' is a list");
        axis_property[k] = static_cast<int>(p);
      }
    }
  }
  for (int k = 0; k < 3; ++k) {
    if (axis_property[k] < 0) {
      Fail(source, std::string("vertex element has no property '") + static_cast<char>('x' + k) + "'");
    }
  }
  // Every item takes at least one byte (binary) or one line (ASCII): no count can exceed the file.
  for (const PlyElement& e : header.elements) {
    if (static_cast<std::uint64_t>(e.count) > bytes.size()) {
      Fail(source, "truncated: element '" + e.name + "' says " + std::to_string(e.count) +
                       " items; the file has " + std::to_string(bytes.size()) + " bytes");
    }
  }
  Eigen::Matrix3Xd points(3, static_cast<Eigen::Index>(vertex.count));
  std::size_t pos = header.data_start;
  const bool big = header.format == PlyHeader::kBig;
  for (std::size_t e = 0; e <= vertex_element; ++e) {
    const PlyElement& element = header.elements[e];
    const bool keep = e == vertex_element;
    for (std::int64_t i = 0; i < element.count; ++i) {
      // Built only for a message (a string per point cost a second per 10^7 points).
      auto where = [&] { return "element '" + element.name + "' item " + std::to_string(i); };
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      if (header.format == PlyHeader::kAscii) {
        std::string line;
        std::vector<std::string> t;
        while (t.empty()) {
          if (!NextLine(bytes, &pos, &line)) Fail(source, "truncated: the data ends at " + where());
          t = Tokens(line);
        }
        std::size_t next = 0;
        for (std::size_t q = 0; q < element.properties.size(); ++q) {
          const PlyProperty& prop = element.properties[q];
          std::int64_t n = 1;
          if (prop.is_list) {
            if (next >= t.size()) Fail(source, where() + ": too few numbers");
            n = ParseCount(source, where() + " list length", t[next++]);
          }
          for (std::int64_t c = 0; c < n; ++c) {
            if (next >= t.size()) Fail(source, where() + ": too few numbers");
            const std::string& token = t[next++];
            if (keep) {
              for (int k = 0; k < 3; ++k) {
                if (axis_property[k] == static_cast<int>(q)) p[k] = ParseAsciiNumber(source, i, token);
              }
            }
          }
        }
        if (next != t.size()) Fail(source, where() + ": " + std::to_string(t.size()) + " numbers, expected " + std::to_string(next));
      } else {
        const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
        for (std::size_t q = 0; q < element.properties.size(); ++q) {
          const PlyProperty& prop = element.properties[q];
          std::int64_t n = 1;
          if (prop.is_list) {
            if (pos + prop.count_scalar.size > bytes.size()) Fail(source, "truncated: the data ends at " + where());
            const double count = ReadScalar(data + pos, prop.count_scalar, big);
            if (count < 0 || count > 1e15) Fail(source, where() + ": list length " + std::to_string(count));
            n = static_cast<std::int64_t>(count);
            pos += prop.count_scalar.size;
          }
          if (static_cast<std::uint64_t>(n) * prop.scalar.size > bytes.size() - pos) {
            Fail(source, "truncated: the data ends at " + where());
          }
          if (keep) {
            for (int k = 0; k < 3; ++k) {
              if (axis_property[k] == static_cast<int>(q)) p[k] = ReadScalar(data + pos, prop.scalar, big);
            }
          }
          pos += static_cast<std::size_t>(n) * prop.scalar.size;
        }
      }
      if (keep) {
        CheckFinitePoint(source, i, p);
        points.col(static_cast<Eigen::Index>(i)) = p;
      }
    }
  }
  return points;
}

Eigen::Matrix3Xd ReadPlyPoints(const std::string& path) {
  return ParsePlyPoints(ReadWholeFile(path), path);
}

bool IsPlyPointCloud(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  // The header is text and short; 64 KiB holds any sensible one.
  std::string head(1 << 16, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  try {
    return PlyFaceCount(ParsePlyHeader(head, path)) == 0;
  } catch (const std::invalid_argument&) {
    return false;
  }
}

// ------------------------------------------------------------------------------- voxelization

OccupancyGrid VoxelizePoints(const std::string& what, const Eigen::Matrix3Xd& points,
                             double voxel_size) {
  if (!(voxel_size > 0.0) || !std::isfinite(voxel_size)) {
    throw std::invalid_argument(what + ": voxel size must be positive and finite");
  }
  if (points.cols() == 0) throw std::invalid_argument(what + ": no point");
  const double limit = static_cast<double>(std::numeric_limits<int>::max() / 2);
  Eigen::Array3d lo = Eigen::Array3d::Constant(limit);
  Eigen::Array3d hi = Eigen::Array3d::Constant(-limit);
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    const Eigen::Array3d key = (points.col(i).array() / voxel_size).floor();
    if ((key.abs() >= limit).any()) {
      std::ostringstream message;
      message << what << ": point " << i << " (" << points.col(i).transpose()
              << ") is too far from the origin for voxels of " << voxel_size << " m";
      throw std::invalid_argument(message.str());
    }
    lo = lo.min(key);
    hi = hi.max(key);
  }
  const Eigen::Vector3i key_lo = lo.cast<int>().matrix();
  const Eigen::Array3d extent = hi - lo + 1.0;
  if ((extent > static_cast<double>(kMaxGridCells)).any() ||
      extent.prod() > static_cast<double>(kMaxGridCells)) {
    std::ostringstream message;
    message << what << ": the points span " << extent.transpose() << " voxels of " << voxel_size
            << " m; more than " << kMaxGridCells << " cells: use a larger --voxel";
    throw std::invalid_argument(message.str());
  }
  OccupancyGrid grid = MakeGrid(what, voxel_size, voxel_size * key_lo.cast<double>(),
                                extent.cast<int>().matrix(), Cell::kFree);
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    Eigen::Vector3i c = (points.col(i).array() / voxel_size).floor().cast<int>().matrix();
    // p / h rounds: step to the cell whose [k h, (k + 1) h) (as computed) holds the point.
    for (int k = 0; k < 3; ++k) {
      const double p = points(k, i);
      if (p < c[k] * voxel_size && c[k] > key_lo[k]) --c[k];
      if (p >= (c[k] + 1) * voxel_size && c[k] - key_lo[k] + 1 < grid.size[k]) ++c[k];
    }
    c -= key_lo;
    grid.cells[static_cast<std::size_t>(grid.Index(c.x(), c.y(), c.z()))] = Cell::kOccupied;
  }
  return grid;
}

Environment LoadPointCloudEnvironment(const std::string& path, const LoadOptions& options) {
  ValidateLoadOptions(options);
  const std::string extension = Lower(std::filesystem::path(path).extension().string());
  Eigen::Matrix3Xd points;
  if (extension == ".pcd") {
    points = ReadPcdPoints(path);
  } else if (extension == ".ply") {
    points = ReadPlyPoints(path);
  } else {
    Fail(path, "not a point cloud (expected .pcd or .ply)");
  }
  const OccupancyGrid grid = VoxelizePoints(path, points, options.voxel_size);
  points = Eigen::Matrix3Xd();  // freed before the boxes are made
  return OccupancyEnvironment(path, grid, options);
}

}  // namespace clutterfly::environment
