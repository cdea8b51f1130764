// Large scenes: axis-aligned boxes are drawn instanced (report_builder.h kInstancedBoxesFrom).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "clutterfly/environment/occupancy.h"
#include "clutterfly/environment/primitives.h"
#include "clutterfly/report/report.h"
#include "clutterfly/report/report_builder.h"

namespace clutterfly::report {
namespace {

io::TrajectoryRecord StraightPlan(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  Eigen::MatrixXd p(2, 3);
  p.row(0) = a.transpose();
  p.row(1) = b.transpose();
  io::TrajectoryRecord record;
  record.trajectory = trajectory::PiecewisePolynomial({2.0}, {p});
  return record;
}

environment::Environment BoxField(int boxes) {
  environment::Environment env;
  env.name = "field";
  env.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(100, 10, 2));
  for (int i = 0; i < boxes; ++i) {
    const Eigen::Vector3d lo(0.1 * i, 5.0 + (i % 3), 0.5);
    env.obstacles.push_back(environment::MakeAxisAlignedBox(
        "box_" + std::to_string(i), lo, lo + Eigen::Vector3d(0.05, 0.2, 0.3 + 0.001 * i)));
  }
  // One rotated box: drawn as a mesh however many boxes there are.
  env.obstacles.push_back(environment::MakeBox("rotated", {50, 2, 1}, {0.3, 0.3, 0.3}, {0, 0, 0.4}));
  env.start = Eigen::Vector3d(1, 1, 1);
  env.goal = Eigen::Vector3d(99, 1, 1);
  return env;
}

TEST(ReportBoxes, ManyAxisAlignedBoxesAreInstancedOthersMeshed) {
  const environment::Environment env = BoxField(static_cast<int>(kInstancedBoxesFrom));
  const io::TrajectoryRecord plan = StraightPlan(env.start, env.goal);
  ReportInputs in;
  in.environment = &env;
  in.plan = &plan;
  const ReportData data = BuildReport(in);
  ASSERT_EQ(data.scene.obstacle_boxes.size(), kInstancedBoxesFrom);
  ASSERT_EQ(data.scene.obstacles.size(), 1u);
  EXPECT_EQ(data.scene.obstacles[0].name, "rotated");
  EXPECT_EQ(data.scene.inflated_obstacles.size(), 1u);
  for (std::size_t i = 0; i < kInstancedBoxesFrom; ++i) {
    // Each instanced box is exactly its obstacle's set: the bounding box of its vertices.
    EXPECT_TRUE(data.scene.obstacle_boxes[i].isApprox(env.obstacles[i].hull.BoundingBox(), 0.0));
  }
  const nlohmann::json j = nlohmann::json::parse(ReportDataJson(data));
  const auto& flat = j["scene"]["boxes"];
  ASSERT_EQ(flat.size(), 6 * kInstancedBoxesFrom);
  EXPECT_DOUBLE_EQ(flat[6 * 7 + 0].get<double>(), env.obstacles[7].hull.BoundingBox().min().x());
  EXPECT_DOUBLE_EQ(flat[6 * 7 + 5].get<double>(), env.obstacles[7].hull.BoundingBox().max().z());
  EXPECT_EQ(j["scene"]["obstacles"].size(), 1u);
}

TEST(ReportBoxes, SmallScenesKeepAMeshPerObstacle) {
  const environment::Environment env = BoxField(20);
  const io::TrajectoryRecord plan = StraightPlan(env.start, env.goal);
  ReportInputs in;
  in.environment = &env;
  in.plan = &plan;
  const ReportData data = BuildReport(in);
  EXPECT_TRUE(data.scene.obstacle_boxes.empty());
  EXPECT_EQ(data.scene.obstacles.size(), 21u);
  EXPECT_EQ(data.scene.inflated_obstacles.size(), 21u);
  EXPECT_FALSE(nlohmann::json::parse(ReportDataJson(data))["scene"].contains("boxes"));
}

}  // namespace
}  // namespace clutterfly::report
