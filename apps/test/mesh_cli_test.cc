// `clutterfly plan` on a mesh file (data/meshes/room.obj): through the door of a hollow room's
// dividing wall and under a table, both single non-convex meshes; checked against the room's
// geometry as data/meshes/generate_meshes.py defines it (boxes), not against the planner.
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/io/trajectory_json.h"
#include "run_cli.h"

namespace clutterfly::cli {
namespace {

using ::testing::HasSubstr;

const std::string kRoom = std::string(CLUTTERFLY_DATA_DIR) + "/meshes/room.obj";

/** The solids of room.obj as boxes: the shell (floor, ceiling, 4 walls), the dividing wall
without its door, the table's top and legs. */
std::vector<Eigen::AlignedBox3d> RoomBoxes() {
  using B = Eigen::AlignedBox3d;
  using V = Eigen::Vector3d;
  std::vector<B> boxes = {
      B(V(-0.1, -0.1, -0.1), V(3.1, 1.7, 0.0)),   // floor
      B(V(-0.1, -0.1, 1.2), V(3.1, 1.7, 1.3)),    // ceiling
      B(V(-0.1, -0.1, -0.1), V(0.0, 1.7, 1.3)),   // walls
      B(V(3.0, -0.1, -0.1), V(3.1, 1.7, 1.3)),
      B(V(-0.1, -0.1, -0.1), V(3.1, 0.0, 1.3)),
      B(V(-0.1, 1.6, -0.1), V(3.1, 1.7, 1.3)),
      B(V(1.4, -0.1, -0.1), V(1.5, 0.55, 1.3)),   // divider left of the door
      B(V(1.4, 1.05, -0.1), V(1.5, 1.7, 1.3)),    // right of the door
      B(V(1.4, -0.1, 0.9), V(1.5, 1.7, 1.3)),     // above the door
      B(V(2.0, 0.3, 0.5), V(2.8, 1.3, 0.56)),     // table top
  };
  for (double x : {2.0, 2.74}) {
    for (double y : {0.3, 1.24}) boxes.emplace_back(V(x, y, 0.0), V(x + 0.06, y + 0.06, 0.5));
  }
  return boxes;
}

TEST(MeshCli, PlansThroughTheDoorAndUnderTheTable) {
  TempDir dir;
  const std::string out = dir.File("room.json");
  const CliRun run =
      RunCli("plan " + kRoom + " --start 0.5,0.8,0.6 --goal 2.4,0.8,0.25 -o " + out);
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  const io::TrajectoryRecord record = io::ReadTrajectoryJson(out);
  const trajectory::PiecewisePolynomial& traj = record.trajectory;
  const double radius = 0.06;
  const std::vector<Eigen::AlignedBox3d> boxes = RoomBoxes();
  const int samples = 4000;
  double clearance = 1e9;
  bool through_door = false;
  for (int i = 0; i <= samples; ++i) {
    const double t = traj.total_duration() * i / samples;
    const Eigen::Vector3d p = traj.Position(t);
    for (const Eigen::AlignedBox3d& b : boxes) clearance = std::min(clearance, b.exteriorDistance(p));
    if (std::abs(p.x() - 1.45) < 0.05) {
      // In the wall's thickness: inside the door opening.
      EXPECT_GT(p.y(), 0.55);
      EXPECT_LT(p.y(), 1.05);
      EXPECT_LT(p.z(), 0.9);
      through_door = true;
    }
  }
  EXPECT_TRUE(through_door);
  // The vehicle's sphere keeps off the true geometry (the certificate is against the pieces).
  EXPECT_GT(clearance, radius);
  // It ends under the table top, between the legs.
  const Eigen::Vector3d end = traj.Position(traj.total_duration());
  EXPECT_NEAR((end - Eigen::Vector3d(2.4, 0.8, 0.25)).norm(), 0.0, 1e-6);
  EXPECT_LT(end.z() + radius, 0.5);
}

TEST(MeshCli, BadMeshesExitTwoNamingTheFile) {
  TempDir dir;
  const std::string out = dir.File("never.json");
  const CliRun open = RunCli("plan " + std::string(CLUTTERFLY_DATA_DIR) +
                             "/meshes/open_box.obj --start 0,0,0.5 --goal 1,1,0.5 -o " + out);
  EXPECT_EQ(open.exit_code, 2);
  EXPECT_THAT(open.err, HasSubstr("open_box.obj: mesh 'open_box' is not closed: 4 open edges"));
  const CliRun missing = RunCli("plan " + dir.File("nothere.obj") + " -o " + out);
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, HasSubstr("nothere.obj: no such file"));
  const CliRun tolerance = RunCli("plan " + kRoom + " --decomposition-tolerance -1 -o " + out);
  EXPECT_EQ(tolerance.exit_code, 2);
  EXPECT_THAT(tolerance.err, HasSubstr("--decomposition-tolerance"));
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace clutterfly::cli
