// OctoMap .bt / .ot reader and the map's voxel grid (octomap_map.h).

#include "clutterfly/environment/octomap_map.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace clutterfly::environment {
namespace {

constexpr int kTreeDepth = 16;
constexpr int kKeyRange = 1 << kTreeDepth;
constexpr int kKeyCentre = 1 << (kTreeDepth - 1);

[[noreturn]] void Fail(const std::string& source, const std::string& what) {
  throw std::invalid_argument(source + ": " + what);
}

class Reader {
 public:
  Reader(const std::string& bytes, const std::string& source) : bytes_(bytes), source_(source) {}

  std::size_t pos() const { return pos_; }
  void set_pos(std::size_t pos) { pos_ = pos; }
  std::size_t remaining() const { return bytes_.size() - pos_; }

  const unsigned char* Take(std::size_t n, const char* what) {
    if (n > remaining()) {
      Fail(source_, std::string("truncated: the data ends inside ") + what + " at byte " +
                        std::to_string(pos_));
    }
    const auto* p = reinterpret_cast<const unsigned char*>(bytes_.data()) + pos_;
    pos_ += n;
    return p;
  }

 private:
  const std::string& bytes_;
  const std::string& source_;
  std::size_t pos_{0};
};

struct Parse {
  OctoMapTree* tree;
  Reader* reader;
  const std::string* source;
  std::size_t value_bytes{4};  // .ot: the node's data (float log-odds, then extra bytes)
  std::int64_t nodes{0};
  std::int64_t max_nodes{0};
};

void AddLeaf(Parse* parse, const Eigen::Vector3i& key, int depth, bool occupied) {
  parse->tree->leaves.push_back(OctoMapLeaf{key, depth, occupied});
}

Eigen::Vector3i ChildKey(const Eigen::Vector3i& key, int child_depth, int child) {
  const int half = 1 << (kTreeDepth - child_depth);
  return key + Eigen::Vector3i((child & 1) ? half : 0, (child & 2) ? half : 0, (child & 4) ? half : 0);
}

void CountNode(Parse* parse) {
  if (++parse->nodes > parse->max_nodes) {
    Fail(*parse->source, "corrupt: the tree has more nodes than the header's size " +
                             std::to_string(parse->max_nodes));
  }
}

// .bt: the node at `depth` with min key `key` is an inner node; read its children.
void ReadBinaryNode(Parse* parse, const Eigen::Vector3i& key, int depth) {
  const unsigned char* flags = parse->reader->Take(2, "a node's child flags");
  int inner[8];
  int inner_count = 0;
  for (int child = 0; child < 8; ++child) {
    const unsigned bits = (flags[child / 4] >> (2 * (child % 4))) & 3u;
    if (bits == 0) continue;  // unknown
    CountNode(parse);
    if (depth + 1 > kTreeDepth || (bits == 3 && depth + 1 == kTreeDepth)) {
      Fail(*parse->source, "corrupt: a node below the tree's depth of 16");
    }
    if (bits == 3) {
      inner[inner_count++] = child;
    } else {
      AddLeaf(parse, ChildKey(key, depth + 1, child), depth + 1, /*occupied=*/bits == 2);
    }
  }
  for (int c = 0; c < inner_count; ++c) {
    ReadBinaryNode(parse, ChildKey(key, depth + 1, inner[c]), depth + 1);
  }
}

// .ot: one node (value, child flags, children).
void ReadFullNode(Parse* parse, const Eigen::Vector3i& key, int depth) {
  CountNode(parse);
  const unsigned char* data = parse->reader->Take(parse->value_bytes, "a node's value");
  float log_odds;
  std::memcpy(&log_odds, data, 4);
  if (!std::isfinite(log_odds)) {
    Fail(*parse->source, "corrupt: a node's log-odds is " + std::to_string(log_odds));
  }
  const unsigned children = *parse->reader->Take(1, "a node's child flags");
  if (children == 0) {
    AddLeaf(parse, key, depth, log_odds >= 0.0f);
    return;
  }
  if (depth == kTreeDepth) Fail(*parse->source, "corrupt: a node below the tree's depth of 16");
  for (int child = 0; child < 8; ++child) {
    if (children & (1u << child)) ReadFullNode(parse, ChildKey(key, depth + 1, child), depth + 1);
  }
}

}  // namespace

OctoMapTree ParseOctoMap(const std::string& bytes, bool binary, const std::string& source) {
  const std::string first = binary ? "# Octomap OcTree binary file" : "# Octomap OcTree file";
  if (bytes.compare(0, first.size(), first) != 0) {
    Fail(source, std::string("not an OctoMap ") + (binary ? ".bt" : ".ot") +
                     " file: the first line is not '" + first + "'");
  }
  // The header: lines of "KEY VALUE" and comments up to "data" (as OctoMap's readHeader()).
  std::size_t pos = bytes.find('\n');
  if (pos == std::string::npos) Fail(source, "truncated: the header ends on its first line");
  ++pos;
  OctoMapTree tree;
  bool has_res = false;
  bool has_size = false;
  bool has_data = false;
  for (int line = 2; !has_data; ++line) {
    if (line > 1000) Fail(source, "no 'data' line in the first 1000 header lines");
    const std::size_t end = bytes.find('\n', pos);
    if (end == std::string::npos) Fail(source, "truncated: the header has no 'data' line");
    std::string text = bytes.substr(pos, end - pos);
    pos = end + 1;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    std::istringstream in(text);
    std::string key;
    if (!(in >> key) || key[0] == '#') continue;
    std::string value;
    const std::string where = "header line " + std::to_string(line) + ": ";
    if (key == "data") {
      has_data = true;
    } else if (key == "id") {
      if (!(in >> tree.id)) Fail(source, where + "'id' without a value");
    } else if (key == "res") {
      if (!(in >> value)) Fail(source, where + "'res' without a value");
      char* stop = nullptr;
      tree.resolution = std::strtod(value.c_str(), &stop);
      if (*stop != '\0' || !std::isfinite(tree.resolution) || tree.resolution <= 0.0 ||
          tree.resolution > 1e3) {
        Fail(source, where + "res is '" + value + "'; expected a resolution in metres (> 0)");
      }
      has_res = true;
    } else if (key == "size") {
      if (!(in >> value) || value.size() > 15 ||
          !std::all_of(value.begin(), value.end(), [](unsigned char c) { return std::isdigit(c); })) {
        Fail(source, where + "size is '" + value + "'; expected a node count");
      }
      tree.nodes = std::stoll(value);
      has_size = true;
    } else {
      Fail(source, where + "unknown header keyword '" + key + "'");
    }
  }
  if (tree.id.empty()) {
    if (!binary) Fail(source, "no 'id' line in the header");
    tree.id = "OcTree";  // .bt files before OctoMap 1.4 have none
  }
  if (!has_res) Fail(source, "no 'res' line in the header");
  if (!has_size) Fail(source, "no 'size' line in the header");
  Reader reader(bytes, source);
  reader.set_pos(pos);
  Parse parse{&tree, &reader, &source};
  parse.max_nodes = tree.nodes;
  if (!binary) {
    if (tree.id == "OcTree") parse.value_bytes = 4;
    else if (tree.id == "ColorOcTree") parse.value_bytes = 4 + 3;
    else if (tree.id == "OcTreeStamped") parse.value_bytes = 4;  // its time stamp is not written
    else Fail(source, "tree type '" + tree.id + "'; expected OcTree, ColorOcTree or OcTreeStamped");
  }
  if (tree.nodes > 0) {
    // Every node takes at least one byte: a size beyond the file is a corrupt header.
    if (static_cast<std::uint64_t>(tree.nodes) > 8 * (reader.remaining() + 1)) {
      Fail(source, "truncated: the header says " + std::to_string(tree.nodes) +
                       " nodes; the data has " + std::to_string(reader.remaining()) + " bytes");
    }
    tree.leaves.reserve(static_cast<std::size_t>(std::min<std::int64_t>(tree.nodes, 1 << 24)));
    if (binary) {
      parse.nodes = 1;  // the root
      ReadBinaryNode(&parse, Eigen::Vector3i::Zero(), 0);
    } else {
      ReadFullNode(&parse, Eigen::Vector3i::Zero(), 0);
    }
    if (parse.nodes != tree.nodes) {
      Fail(source, "corrupt: the header's size is " + std::to_string(tree.nodes) +
                       " nodes; the tree has " + std::to_string(parse.nodes));
    }
  }
  for (std::size_t p = reader.pos(); p < bytes.size(); ++p) {
    if (!std::isspace(static_cast<unsigned char>(bytes[p]))) {
      Fail(source, "corrupt: " + std::to_string(bytes.size() - reader.pos()) +
                       " bytes after the tree");
    }
  }
  return tree;
}

OccupancyGrid OctoMapGrid(const std::string& what, const OctoMapTree& tree) {
  if (tree.leaves.empty()) Fail(what, "the map has no known cell (an empty tree)");
  Eigen::Vector3i lo = Eigen::Vector3i::Constant(kKeyRange);
  Eigen::Vector3i hi = Eigen::Vector3i::Zero();
  for (const OctoMapLeaf& leaf : tree.leaves) {
    const int size = 1 << (kTreeDepth - leaf.depth);
    lo = lo.cwiseMin(leaf.key);
    hi = hi.cwiseMax(leaf.key + Eigen::Vector3i::Constant(size));
  }
  const Eigen::Vector3d origin = tree.resolution * (lo.array() - kKeyCentre).cast<double>().matrix();
  OccupancyGrid grid = MakeGrid(what, tree.resolution, origin, hi - lo, Cell::kUnknown);
  for (const OctoMapLeaf& leaf : tree.leaves) {
    const int size = 1 << (kTreeDepth - leaf.depth);
    const Eigen::Vector3i a = leaf.key - lo;
    const Cell cell = leaf.occupied ? Cell::kOccupied : Cell::kFree;
    for (int k = a.z(); k < a.z() + size; ++k) {
      for (int j = a.y(); j < a.y() + size; ++j) {
        const std::int64_t row = grid.Index(a.x(), j, k);
        std::fill_n(grid.cells.begin() + row, size, cell);
      }
    }
  }
  return grid;
}

Environment LoadOctoMapEnvironment(const std::string& path, const LoadOptions& options) {
  ValidateLoadOptions(options);
  std::string extension = path.size() >= 3 ? path.substr(path.size() - 3) : "";
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (extension != ".bt" && extension != ".ot") Fail(path, "not an OctoMap file (expected .bt or .ot)");
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, "cannot open the file");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  const OctoMapTree tree = ParseOctoMap(bytes.str(), extension == ".bt", path);
  return OccupancyEnvironment(path, OctoMapGrid(path, tree), options);
}

}  // namespace clutterfly::environment
