#include "clutterfly/environment/point_cloud.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <tuple>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/testing/test_utils.h"

namespace clutterfly::environment {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using testing::ThrowMessage;

Eigen::Matrix3Xd RandomPoints(int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-2.0f, 3.0f);  // float: exact through a float field
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) p.col(i) << u(rng), u(rng), u(rng);
  return p;
}

template <typename T>
void Append(std::string* out, T value, bool big_endian = false) {
  char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  if (big_endian) std::reverse(b, b + sizeof(T));
  out->append(b, sizeof(T));
}

std::string Write(const testing::TempDirectory& dir, const std::string& name, const std::string& bytes) {
  const std::string path = dir.File(name);
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

// A brute-force LZF encoder, written apart from the decoder: at each position the longest
// earlier match (distance <= 8192, length 3..264), else a literal.
std::string LzfCompress(const std::string& in) {
  std::string out;
  std::string literals;
  auto flush = [&] {
    for (std::size_t s = 0; s < literals.size(); s += 32) {
      const std::size_t n = std::min<std::size_t>(32, literals.size() - s);
      out.push_back(static_cast<char>(n - 1));
      out.append(literals, s, n);
    }
    literals.clear();
  };
  std::size_t i = 0;
  while (i < in.size()) {
    std::size_t best = 0;
    std::size_t best_distance = 0;
    for (std::size_t d = 1; d <= std::min<std::size_t>(i, 8192); ++d) {
      std::size_t len = 0;
      while (len < 264 && i + len < in.size() && in[i + len] == in[i + len - d]) ++len;
      if (len > best) {
        best = len;
        best_distance = d;
      }
    }
    if (best >= 3) {
      flush();
      const std::size_t len = best - 2;
      const std::size_t off = best_distance - 1;
      if (len < 7) {
        out.push_back(static_cast<char>((len << 5) | (off >> 8)));
      } else {
        out.push_back(static_cast<char>((7 << 5) | (off >> 8)));
        out.push_back(static_cast<char>(len - 7));
      }
      out.push_back(static_cast<char>(off & 255));
      i += best;
    } else {
      literals.push_back(in[i++]);
    }
  }
  flush();
  return out;
}

TEST(Lzf, DecodesWhatAnIndependentEncoderWrote) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    std::string data;
    const int n = 50 + trial * 97;
    for (int i = 0; i < n; ++i) {
      // Runs and repeats so that back references (overlapping ones too) occur.
      data.push_back(static_cast<char>(trial % 2 == 0 ? rng() % 4 : (i / 7) % 256));
    }
    const std::string packed = LzfCompress(data);
    EXPECT_EQ(LzfDecompress(packed, data.size()), data);
  }
  EXPECT_THAT(ThrowMessage([] { (void)LzfDecompress(std::string("\x20\x05", 2), 10); }),
              HasSubstr("before the start"));
  EXPECT_THAT(ThrowMessage([] { (void)LzfDecompress(std::string("\x03" "ab", 3), 4); }),
              HasSubstr("past the end"));
  EXPECT_THAT(ThrowMessage([] { (void)LzfDecompress(std::string("\x01" "ab", 3), 3); }),
              HasSubstr("decompresses to 2"));
}

std::string PcdHeader(const std::string& fields, const std::string& size, const std::string& type,
                      const std::string& count, int width, int height, const std::string& data) {
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS " + fields +
         "\nSIZE " + size + "\nTYPE " + type + "\nCOUNT " + count + "\nWIDTH " +
         std::to_string(width) + "\nHEIGHT " + std::to_string(height) +
         "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(width * height) + "\nDATA " + data +
         "\n";
}

TEST(Pcd, AsciiBinaryAndCompressedGiveThePoints) {
  const Eigen::Matrix3Xd p = RandomPoints(300, 1);
  const int n = static_cast<int>(p.cols());
  // Fields: rgb (U4), x (F4), normal (F4 x 3), y (F8), z (F4), label (U1).
  const std::string fields = "rgb x normal y z label";
  const std::string sizes = "4 4 4 8 4 1";
  const std::string types = "U F F F F U";
  const std::string counts = "1 1 3 1 1 1";
  std::string ascii = PcdHeader(fields, sizes, types, counts, n, 1, "ascii");
  std::string binary = PcdHeader(fields, sizes, types, counts, n, 1, "binary");
  std::string soa[6];
  for (int i = 0; i < n; ++i) {
    char line[256];
    std::snprintf(line, sizeof line, "%d %.17g 0 0 1 %.17g %.17g 3\n", i, p(0, i), p(1, i), p(2, i));
    ascii += line;
    Append<std::uint32_t>(&binary, static_cast<std::uint32_t>(i));
    Append<float>(&binary, static_cast<float>(p(0, i)));
    for (int c = 0; c < 3; ++c) Append<float>(&binary, 0.5f);
    Append<double>(&binary, p(1, i));
    Append<float>(&binary, static_cast<float>(p(2, i)));
    Append<std::uint8_t>(&binary, 3);
    Append<std::uint32_t>(&soa[0], static_cast<std::uint32_t>(i));
    Append<float>(&soa[1], static_cast<float>(p(0, i)));
    for (int c = 0; c < 3; ++c) Append<float>(&soa[2], 0.5f);
    Append<double>(&soa[3], p(1, i));
    Append<float>(&soa[4], static_cast<float>(p(2, i)));
    Append<std::uint8_t>(&soa[5], 3);
  }
  std::string raw;
  for (const std::string& s : soa) raw += s;
  const std::string packed = LzfCompress(raw);
  std::string compressed = PcdHeader(fields, sizes, types, counts, n, 1, "binary_compressed");
  Append<std::uint32_t>(&compressed, static_cast<std::uint32_t>(packed.size()));
  Append<std::uint32_t>(&compressed, static_cast<std::uint32_t>(raw.size()));
  compressed += packed;
  for (const std::string* bytes : {&ascii, &binary, &compressed}) {
    const Eigen::Matrix3Xd q = ParsePcdPoints(*bytes, "cloud.pcd");
    ASSERT_EQ(q.cols(), n);
    EXPECT_EQ((q - p).cwiseAbs().maxCoeff(), 0.0);
  }
}

TEST(Pcd, InvalidPointsOfAnOrganizedCloudAreSkippedOthersAreErrors) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::string organized = PcdHeader("x y z", "4 4 4", "F F F", "1 1 1", 2, 2, "binary");
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < 3; ++k) Append<float>(&organized, i == 2 ? nan : static_cast<float>(i));
  }
  EXPECT_EQ(ParsePcdPoints(organized, "depth.pcd").cols(), 3);
  std::string flat = PcdHeader("x y z", "4 4 4", "F F F", "1 1 1", 4, 1, "ascii");
  flat += "0 0 0\n1 1 1\n2 nan 2\n3 3 3\n";
  EXPECT_THAT(ThrowMessage([&] { (void)ParsePcdPoints(flat, "scan.pcd"); }),
              AllOf(HasSubstr("scan.pcd"), HasSubstr("point 2"), HasSubstr("y is nan")));
  std::string inf = PcdHeader("x y z", "4 4 4", "F F F", "1 1 1", 2, 2, "ascii");
  inf += "0 0 0\n1 1 1\ninf 0 0\n3 3 3\n";
  EXPECT_THAT(ThrowMessage([&] { (void)ParsePcdPoints(inf, "scan.pcd"); }),
              AllOf(HasSubstr("point 2"), HasSubstr("x is inf")));
}

TEST(Pcd, MalformedFilesNameTheFileAndTheProblem) {
  const std::string header = PcdHeader("x y z", "4 4 4", "F F F", "1 1 1", 10, 1, "binary");
  EXPECT_THAT(ThrowMessage([&] { (void)ParsePcdPoints(header + std::string(20, '\0'), "a.pcd"); }),
              AllOf(HasSubstr("a.pcd"), HasSubstr("truncated")));
  EXPECT_THAT(ThrowMessage([&] {
                (void)ParsePcdPoints(PcdHeader("x y intensity", "4 4 4", "F F F", "1 1 1", 1, 1,
                                               "ascii") + "1 2 3\n",
                                     "b.pcd");
              }),
              AllOf(HasSubstr("b.pcd"), HasSubstr("no field 'z'")));
  EXPECT_THAT(ThrowMessage([&] { (void)ParsePcdPoints("VERSION 0.7\nFIELDS x y z\n", "c.pcd"); }),
              AllOf(HasSubstr("c.pcd"), HasSubstr("DATA")));
  std::string lying = PcdHeader("x y z", "4 4 4", "F F F", "1 1 1", 10, 1, "binary_compressed");
  Append<std::uint32_t>(&lying, 4);
  Append<std::uint32_t>(&lying, 120);
  lying += std::string("\x20\x00\x00\x00", 4);
  EXPECT_THAT(ThrowMessage([&] { (void)ParsePcdPoints(lying, "d.pcd"); }),
              AllOf(HasSubstr("d.pcd"), HasSubstr("LZF")));
  EXPECT_THAT(ThrowMessage([&] { (void)ReadPcdPoints("/nonexistent/e.pcd"); }),
              AllOf(HasSubstr("e.pcd"), HasSubstr("cannot open")));
}

std::string PlyCloud(const Eigen::Matrix3Xd& p, const std::string& format) {
  // A preceding element with a list property, a vertex element with extra properties.
  std::string s = "ply\nformat " + format + " 1.0\ncomment written by the test\n"
                  "element camera 1\nproperty list uchar float params\n"
                  "element vertex " + std::to_string(p.cols()) +
                  "\nproperty uchar red\nproperty double x\nproperty float y\nproperty float z\n"
                  "property short label\nend_header\n";
  const bool big = format == "binary_big_endian";
  if (format == "ascii") {
    s += "2 0.5 0.25\n";
    for (Eigen::Index i = 0; i < p.cols(); ++i) {
      char line[200];
      std::snprintf(line, sizeof line, "200 %.17g %.17g %.17g -3\n", p(0, i), p(1, i), p(2, i));
      s += line;
    }
  } else {
    Append<std::uint8_t>(&s, 2);
    Append<float>(&s, 0.5f, big);
    Append<float>(&s, 0.25f, big);
    for (Eigen::Index i = 0; i < p.cols(); ++i) {
      Append<std::uint8_t>(&s, 200);
      Append<double>(&s, p(0, i), big);
      Append<float>(&s, static_cast<float>(p(1, i)), big);
      Append<float>(&s, static_cast<float>(p(2, i)), big);
      Append<std::int16_t>(&s, -3, big);
    }
  }
  return s;
}

TEST(Ply, AsciiAndBothEndiannessesGiveThePoints) {
  const Eigen::Matrix3Xd p = RandomPoints(200, 2);
  for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    const Eigen::Matrix3Xd q = ParsePlyPoints(PlyCloud(p, format), "cloud.ply");
    ASSERT_EQ(q.cols(), p.cols()) << format;
    EXPECT_EQ((q - p).cwiseAbs().maxCoeff(), 0.0) << format;
  }
}

TEST(Ply, MeshesTruncationAndNansAreRefused) {
  const testing::TempDirectory dir;
  const std::string mesh =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_THAT(ThrowMessage([&] { (void)ParsePlyPoints(mesh, "m.ply"); }),
              AllOf(HasSubstr("m.ply"), HasSubstr("1 faces: a mesh")));
  EXPECT_FALSE(IsPlyPointCloud(Write(dir, "m.ply", mesh)));
  const Eigen::Matrix3Xd p = RandomPoints(10, 3);
  EXPECT_TRUE(IsPlyPointCloud(Write(dir, "c.ply", PlyCloud(p, "binary_little_endian"))));
  EXPECT_FALSE(IsPlyPointCloud(Write(dir, "x.ply", "solid nothing\n")));
  std::string cut = PlyCloud(p, "binary_little_endian");
  cut.resize(cut.size() - 5);
  EXPECT_THAT(ThrowMessage([&] { (void)ParsePlyPoints(cut, "t.ply"); }),
              AllOf(HasSubstr("t.ply"), HasSubstr("truncated")));
  const std::string nan =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n0 0 0\n1 nan 0\n";
  EXPECT_THAT(ThrowMessage([&] { (void)ParsePlyPoints(nan, "n.ply"); }),
              AllOf(HasSubstr("n.ply"), HasSubstr("point 1"), HasSubstr("y is nan")));
}

TEST(VoxelizePoints, CellsAreThoseOfTheWholeMultipleGrid) {
  const Eigen::Matrix3Xd p = RandomPoints(400, 4);
  const double h = 0.3;
  const OccupancyGrid grid = VoxelizePoints("cloud", p, h);
  std::set<std::tuple<long, long, long>> keys;  // brute force: floor(p / h) per point
  for (Eigen::Index i = 0; i < p.cols(); ++i) {
    keys.insert({static_cast<long>(std::floor(p(0, i) / h)), static_cast<long>(std::floor(p(1, i) / h)),
                 static_cast<long>(std::floor(p(2, i) / h))});
  }
  std::int64_t occupied = 0;
  for (int k = 0; k < grid.size.z(); ++k) {
    for (int j = 0; j < grid.size.y(); ++j) {
      for (int i = 0; i < grid.size.x(); ++i) {
        const Eigen::Vector3d lo = grid.origin + h * Eigen::Vector3d(i, j, k);
        const std::tuple<long, long, long> key{std::lround(lo.x() / h), std::lround(lo.y() / h),
                                               std::lround(lo.z() / h)};
        const bool expected = keys.count(key) > 0;
        EXPECT_EQ(grid.At(i, j, k) == Cell::kOccupied, expected);
        occupied += expected;
      }
    }
  }
  EXPECT_EQ(occupied, static_cast<std::int64_t>(keys.size()));
  EXPECT_EQ(CountCells(grid).unknown, 0);
  // Every point lies in the grid's block.
  for (Eigen::Index i = 0; i < p.cols(); ++i) EXPECT_TRUE(grid.Box().contains(p.col(i)));
}

TEST(LoadEnvironment, ReadsPcdAndPointCloudPlyByExtension) {
  const testing::TempDirectory dir;
  // Two walls of points 0.05 m apart in y: voxels of 0.1 m.
  Eigen::Matrix3Xd p(3, 0);
  std::string ascii;
  int n = 0;
  for (int i = 0; i < 20; ++i) {
    for (int k = 0; k < 10; ++k) {
      for (const double y : {0.05, 1.95}) {
        p.conservativeResize(3, n + 1);
        p.col(n++) << 0.05 + 0.1 * i, y, 0.05 + 0.1 * k;
      }
    }
  }
  std::string pcd = PcdHeader("x y z", "4 4 4", "F F F", "1 1 1", n, 1, "ascii");
  for (int i = 0; i < n; ++i) {
    char line[100];
    std::snprintf(line, sizeof line, "%.17g %.17g %.17g\n", p(0, i), p(1, i), p(2, i));
    pcd += line;
  }
  LoadOptions options;
  options.voxel_size = 0.1;
  options.unknown = UnknownSpace::kFree;  // recorded, not used: a cloud has no unknown space
  for (const std::string& path :
       {Write(dir, "walls.pcd", pcd), Write(dir, "walls.PLY", PlyCloud(p, "ascii"))}) {
    const Environment env = LoadEnvironment(path, options);
    EXPECT_EQ(env.name, path);
    EXPECT_EQ(env.obstacles.size(), 2u) << path;  // one box per wall
    EXPECT_NEAR(env.bounds.min().y(), 0.0, 1e-9);
    EXPECT_NEAR(env.bounds.max().y(), 2.0, 1e-9);
    EXPECT_NEAR(env.bounds.max().x(), 2.0, 1e-9);
    EXPECT_EQ(env.load_options.unknown, UnknownSpace::kFree);
  }
  options.voxel_size = -1.0;
  EXPECT_THAT(ThrowMessage([&] { (void)LoadEnvironment(dir.File("walls.pcd"), options); }),
              HasSubstr("voxel_size"));
}

}  // namespace
}  // namespace clutterfly::environment
