// Writes the seed corpus of the binary and generated formats into fuzz/corpus/<target>/ (run by
// scripts/fuzz.sh --make-corpus; the YAML and URDF seeds are the files in data/).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "clutterfly/io/crazyswarm_csv.h"
#include "clutterfly/io/lcm_messages.h"
#include "clutterfly/io/poly4d.h"
#include "clutterfly/io/sampled_csv.h"
#include "clutterfly/io/trajectory_json.h"
#include "clutterfly/regions/region_set_io.h"

namespace {

using clutterfly::trajectory::PiecewisePolynomial;

void Write(const std::string& path, const std::string& bytes) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream out(path, std::ios::binary);
  out << bytes;
  if (!out) throw std::runtime_error("cannot write " + path);
}

// A small 4-output trajectory of `pieces` pieces and degree `degree`.
PiecewisePolynomial Example(int pieces, int degree) {
  std::vector<double> durations;
  std::vector<Eigen::MatrixXd> control;
  for (int j = 0; j < pieces; ++j) {
    durations.push_back(0.5 + 0.25 * j);
    Eigen::MatrixXd P(degree + 1, 4);
    for (int i = 0; i <= degree; ++i) {
      const double s = j + static_cast<double>(i) / degree;
      P.row(i) << 0.1 * s, 0.5 + 0.1 * std::sin(s), 0.4 + 0.05 * s * s, 0.01 * s;
    }
    control.push_back(P);
  }
  // Make it continuous: each piece starts where the previous one ends.
  for (int j = 1; j < pieces; ++j) control[j].row(0) = control[j - 1].row(degree);
  return PiecewisePolynomial(durations, control);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_make_corpus FUZZ_CORPUS_DIR\n";
    return 2;
  }
  const std::string dir = argv[1];
  using namespace clutterfly;
  for (int pieces : {1, 3}) {
    for (int degree : {3, 5, 7}) {
      const PiecewisePolynomial t = Example(pieces, degree);
      const std::string tag = std::to_string(pieces) + "x" + std::to_string(degree);
      io::TrajectoryRecord record;
      record.trajectory = t;
      if (pieces == 3) {
        record.piece_regions = {0, 1, 1};
        io::CertificateRecord cert;
        cert.status = "certified";
        cert.min_margin = 0.01;
        cert.pieces_checked = 3;
        cert.faces_checked = 30;
        record.certificate = cert;
        io::EnvironmentReference env;
        env.source = "strings";
        env.name = "strings";
        env.vehicle_radius = 0.06;
        env.start = Eigen::Vector3d(0.1, 0.5, 0.5);
        env.goal = Eigen::Vector3d(1.5, 0.5, 0.5);
        env.waypoints = {Eigen::Vector3d(0.8, 0.5, 0.5)};
        env.bounds = Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d(1.6, 1, 1));
        record.environment = env;
        record.planner["status"] = "optimal";
        record.planner["gap"] = 0.0;
        io::RegionRecord region;
        region.A = Eigen::MatrixX3d::Identity(3, 3);
        region.b = Eigen::Vector3d(1, 1, 1);
        region.seed_kind = "start";
        record.regions = {region};
      }
      Write(dir + "/trajectory_json/" + tag + ".json", io::FormatTrajectoryJson(record));
      if (degree <= 7) Write(dir + "/crazyswarm_csv/" + tag + ".csv", io::FormatCrazyswarmCsv(t));
      Write(dir + "/poly4d/" + tag + ".bin", io::EncodePoly4d(t));
      Write(dir + "/lcm_trajectory/" + tag + ".lcm",
            io::EncodeLcm(io::ToLcmTrajectory(t, {}, pieces == 3, 1234567)));
      Write(dir + "/sampled_csv/" + tag + ".csv", io::FormatTimeSeriesCsv(io::SampleFlatOutputs(t, 20.0)));
    }
  }
  // Region sets: two overlapping boxes, and three in a row.
  for (int n : {2, 3}) {
    std::vector<regions::Region> rs;
    for (int i = 0; i < n; ++i) {
      regions::Region r;
      const Eigen::Vector3d lo(0.4 * i, 0, 0), hi(0.4 * i + 0.6, 1, 1);
      r.polytope = geometry::HPolytope::FromBox(Eigen::AlignedBox3d(lo, hi));
      r.ellipsoid = geometry::Ellipsoid::Ball(0.5 * (lo + hi), 0.25);
      r.seed = 0.5 * (lo + hi);
      r.seed_kind = i == 0 ? "start" : "auto";
      rs.push_back(r);
    }
    Write(dir + "/regions_json/" + std::to_string(n) + "boxes.json",
          regions::RegionSetToJson(regions::RegionSet(rs)));
  }
  return 0;
}
