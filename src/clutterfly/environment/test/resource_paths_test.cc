#include "clutterfly/environment/resource_paths.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/environment/test/scoped_env.h"
#include "clutterfly/testing/test_utils.h"

namespace clutterfly::environment {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

void Touch(const fs::path& path, const std::string& text = "x") {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

void Manifest(const fs::path& folder, const std::string& name) {
  Touch(folder / "package.xml", "<?xml version=\"1.0\"?>\n<package format=\"2\">\n  <name> " + name +
                                    " </name>\n  <version>1.0.0</version>\n</package>\n");
}

// A catkin-like workspace:
//   ws/src/group/alpha/          package.xml names "alpha"
//   ws/src/renamed/              package.xml names "beta" (the folder's name does not count)
//   ws/src/gamma/                no package.xml: the folder's name counts
//   ws/src/alpha_copy/alpha/...  inside package "alpha_copy": packages do not nest
//   ws/src/.hidden/delta/, ws/src/skipped/epsilon/ (CATKIN_IGNORE): not crawled
//   ws/deep/1/2/.../9/zeta/      below kMaxCrawlDepth
class PackageTree : public ::testing::Test {
 protected:
  void SetUp() override {
    const fs::path src = fs::path(dir_.path()) / "ws" / "src";
    Manifest(src / "group" / "alpha", "alpha");
    Touch(src / "group" / "alpha" / "meshes" / "a.stl");
    Manifest(src / "renamed", "beta");
    Touch(src / "renamed" / "b.stl");
    Touch(src / "gamma" / "g.stl");
    Manifest(src / "alpha_copy", "alpha_copy");
    Manifest(src / "alpha_copy" / "inner", "inner");
    Touch(src / ".hidden" / "delta" / "d.stl");
    Touch(src / "skipped" / "CATKIN_IGNORE");
    Touch(src / "skipped" / "epsilon" / "e.stl");
    fs::path deep = fs::path(dir_.path()) / "ws" / "deep";
    for (int i = 0; i < kMaxCrawlDepth + 1; ++i) deep /= std::to_string(i);
    Manifest(deep / "zeta", "zeta");
    ws_ = (fs::path(dir_.path()) / "ws").string();
    src_ = src.string();
  }

  testing::TempDirectory dir_{"clutterfly-packages"};
  std::string ws_;
  std::string src_;
  // Nothing from the machine's environment leaks into the search.
  ScopedEnv ros_{"ROS_PACKAGE_PATH", nullptr};
  ScopedEnv gazebo_{"GAZEBO_MODEL_PATH", nullptr};
  ScopedEnv sdf_{"SDF_PATH", nullptr};
  ScopedEnv ign_{"IGN_GAZEBO_RESOURCE_PATH", nullptr};
  ScopedEnv gz_{"GZ_SIM_RESOURCE_PATH", nullptr};
};

TEST_F(PackageTree, FindsPackagesAsRospackCrawls) {
  EXPECT_EQ(FindPackage("alpha", {ws_}), src_ + "/group/alpha");
  EXPECT_EQ(FindPackage("beta", {ws_}), src_ + "/renamed");
  EXPECT_EQ(FindPackage("renamed", {ws_}), std::nullopt);
  EXPECT_EQ(FindPackage("gamma", {ws_}), src_ + "/gamma");
  EXPECT_EQ(FindPackage("inner", {ws_}), std::nullopt);
  EXPECT_EQ(FindPackage("delta", {ws_}), std::nullopt);
  EXPECT_EQ(FindPackage("epsilon", {ws_}), std::nullopt);
  EXPECT_EQ(FindPackage("zeta", {ws_}), std::nullopt);
  // A search folder that is the package itself.
  EXPECT_EQ(FindPackage("alpha", {src_ + "/group/alpha"}), src_ + "/group/alpha");
  EXPECT_EQ(FindPackage("gamma", {src_ + "/gamma/"}), src_ + "/gamma/");
  EXPECT_EQ(PackageXmlName(src_ + "/renamed"), "beta");
  EXPECT_EQ(PackageXmlName(src_ + "/gamma"), std::nullopt);
}

TEST_F(PackageTree, ResolvesUrisThroughOptionsThenEnvironment) {
  LoadOptions options;
  options.package_paths = {"/nonexistent/first", ws_};
  EXPECT_EQ(ResolveResourceUri("package://alpha/meshes/a.stl", "/elsewhere", options, "r"),
            src_ + "/group/alpha/meshes/a.stl");
  // ROS_PACKAGE_PATH after the options: found there when the options do not have it.
  const ScopedEnv ros("ROS_PACKAGE_PATH", ("/nonexistent/x::" + src_ + "/renamed").c_str());
  EXPECT_EQ(ResolveResourceUri("package://beta/b.stl", ".", {}, "r"), src_ + "/renamed/b.stl");
  EXPECT_EQ(PackageSearchPath({}), (std::vector<std::string>{"/nonexistent/x", src_ + "/renamed"}));
  // The options come first: a second copy of "beta" in them wins.
  const fs::path copy = fs::path(dir_.path()) / "other" / "beta";
  Manifest(copy, "beta");
  Touch(copy / "b.stl");
  LoadOptions first;
  first.package_paths = {(fs::path(dir_.path()) / "other").string()};
  EXPECT_EQ(ResolveResourceUri("package://beta/b.stl", ".", first, "r"), (copy / "b.stl").string());
  // file:// and plain paths: absolute as they are, relative against the base folder.
  EXPECT_EQ(ResolveResourceUri("file://" + src_ + "/gamma/g.stl", ".", {}, "r"), src_ + "/gamma/g.stl");
  EXPECT_EQ(ResolveResourceUri("gamma/g.stl", src_, {}, "r"), src_ + "/gamma/g.stl");
  EXPECT_EQ(ResolveResourceUri("file://g.stl", src_ + "/gamma", {}, "r"), src_ + "/gamma/g.stl");
}

TEST_F(PackageTree, ResolvesModelUrisThroughGazeboVariables) {
  const fs::path models = fs::path(dir_.path()) / "models";
  Touch(models / "table" / "model.sdf");
  Touch(models / "table" / "meshes" / "t.stl");
  const fs::path more = fs::path(dir_.path()) / "more";
  Touch(more / "chair" / "model.sdf");
  {
    const ScopedEnv gazebo("GAZEBO_MODEL_PATH", models.string().c_str());
    EXPECT_EQ(ResolveResourceUri("model://table/meshes/t.stl", ".", {}, "r"),
              (models / "table" / "meshes" / "t.stl").string());
    EXPECT_EQ(ResolveResourceUri("model://table", ".", {}, "r"), (models / "table").string());
  }
  {
    const ScopedEnv sdf("SDF_PATH", ("/nonexistent:" + more.string()).c_str());
    EXPECT_EQ(ResolveResourceUri("model://chair/model.sdf", ".", {}, "r"),
              (more / "chair" / "model.sdf").string());
  }
  {
    const ScopedEnv gz("GZ_SIM_RESOURCE_PATH", more.string().c_str());
    EXPECT_EQ(FindModel("chair", ModelSearchPath({})), (more / "chair").string());
  }
  // Models are not crawled (Gazebo's rule): the chair is one level too deep here.
  LoadOptions options;
  options.package_paths = {dir_.path()};
  EXPECT_EQ(FindModel("chair", ModelSearchPath(options)), std::nullopt);
}

TEST_F(PackageTree, ErrorsNameTheUriTheRequesterAndEveryFolderSearched) {
  LoadOptions options;
  options.package_paths = {ws_, "/nonexistent/p"};
  const ScopedEnv ros("ROS_PACKAGE_PATH", "/nonexistent/ros");
  EXPECT_THAT([&] { (void)ResolveResourceUri("package://missing/m.stl", ".", options, "f.urdf:3: link 'a'"); },
              ThrowsMessage<std::invalid_argument>(AllOf(
                  HasSubstr("f.urdf:3: link 'a': 'package://missing/m.stl': package 'missing' not found: searched "),
                  HasSubstr(ws_ + ", /nonexistent/p, /nonexistent/ros (--package-path, then ROS_PACKAGE_PATH)"))));
  EXPECT_THAT([&] { (void)ResolveResourceUri("package://alpha/meshes/nothere.stl", ".", options, "r"); },
              ThrowsMessage<std::invalid_argument>(AllOf(
                  HasSubstr("r: 'package://alpha/meshes/nothere.stl': package 'alpha' is " + src_ + "/group/alpha"),
                  HasSubstr("has no 'meshes/nothere.stl'"))));
  EXPECT_THAT([&] { (void)ResolveResourceUri("model://ghost/model.sdf", ".", {}, "w.sdf"); },
              ThrowsMessage<std::invalid_argument>(AllOf(
                  HasSubstr("w.sdf: 'model://ghost/model.sdf': model 'ghost' not found: no folder to search"),
                  HasSubstr("GAZEBO_MODEL_PATH, SDF_PATH"))));
  EXPECT_THAT([&] { (void)ResolveResourceUri("package:///x.stl", ".", {}, "r"); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("r: 'package:///x.stl': no package name")));
  EXPECT_THAT([&] { (void)ResolveResourceUri("http://example.com/x.stl", ".", {}, "r"); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("unknown URI scheme 'http://'")));
  EXPECT_THAT([&] { (void)ResolveResourceUri("nothere.stl", src_, {}, "r"); },
              ThrowsMessage<std::invalid_argument>(
                  HasSubstr("r: 'nothere.stl': no such file (looked at " + src_ + "/nothere.stl)")));
  EXPECT_THAT([&] { (void)ResolveResourceUri("", ".", {}, "r"); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("r: empty URI")));
}

TEST(ScopedEnvTest, RestoresTheVariable) {
  ::setenv("CLUTTERFLY_SCOPED_ENV_TEST", "before", 1);
  {
    const ScopedEnv e("CLUTTERFLY_SCOPED_ENV_TEST", "during");
    EXPECT_STREQ(std::getenv("CLUTTERFLY_SCOPED_ENV_TEST"), "during");
    const ScopedEnv f("CLUTTERFLY_SCOPED_ENV_TEST", nullptr);
    EXPECT_EQ(std::getenv("CLUTTERFLY_SCOPED_ENV_TEST"), nullptr);
  }
  EXPECT_STREQ(std::getenv("CLUTTERFLY_SCOPED_ENV_TEST"), "before");
  ::unsetenv("CLUTTERFLY_SCOPED_ENV_TEST");
}

}  // namespace
}  // namespace clutterfly::environment
