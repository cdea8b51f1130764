// URDF with package:// meshes and SDFormat worlds through the binary: --package-path, the
// environment variables, and the errors (exit 2, one line naming the file, the URI and the
// folders searched).

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "run_cli.h"

namespace clutterfly::cli {
namespace {

using ::testing::HasSubstr;

const std::string kPackages =
    CLUTTERFLY_SOURCE_DIR "/src/clutterfly/environment/test/ros_packages";
const std::string kCrazyflieUrdf = kPackages + "/crazyflie_description/urdf/crazyflie2.urdf";
// Nothing from the machine's environment: the search is what the test says.
const std::string kNoSearchPath =
    "ROS_PACKAGE_PATH= GAZEBO_MODEL_PATH= SDF_PATH= IGN_GAZEBO_RESOURCE_PATH= GZ_SIM_RESOURCE_PATH=";

void ExpectOneLine(const std::string& err) {
  ASSERT_FALSE(err.empty());
  EXPECT_EQ(err.find('\n'), err.size() - 1) << "more than one line: " << err;
}

TEST(RobotFilesCli, CrazyflieUrdfLoadsWithItsPackageAndNamesTheSearchWithout) {
  const CliRun missing = RunCli("env show " + kCrazyflieUrdf, "", kNoSearchPath);
  EXPECT_EQ(missing.exit_code, 2) << missing.err << missing.out;
  ExpectOneLine(missing.err);
  EXPECT_THAT(missing.err, HasSubstr(kCrazyflieUrdf + ":3: link 'base_link' collision 0 mesh: "
                                     "'package://crazyflie_description/meshes/crazyflie2_collision.stl': "
                                     "package 'crazyflie_description' not found: no folder to search"));
  EXPECT_THAT(missing.err, HasSubstr("--package-path"));

  const CliRun found = RunCli("env show " + kCrazyflieUrdf + " --package-path " + kPackages, "", kNoSearchPath);
  EXPECT_EQ(found.exit_code, 0) << found.err;
  const CliRun from_env = RunCli("env show " + kCrazyflieUrdf, "", "ROS_PACKAGE_PATH=" + kPackages);
  EXPECT_EQ(from_env.exit_code, 0) << from_env.err;
  EXPECT_EQ(from_env.out, found.out);
}

TEST(RobotFilesCli, SdfWorldWithAMissingModel) {
  const TempDir dir;
  std::filesystem::create_directories(dir.File("models"));
  std::ofstream(dir.File("ghost.world"))
      << "<?xml version=\"1.0\"?>\n<sdf version=\"1.8\">\n  <world name=\"w\">\n"
         "    <include><uri>model://ghost_table</uri></include>\n  </world>\n</sdf>\n";
  const CliRun run = RunCli("plan " + dir.File("ghost.world") + " --package-path " + dir.File("models") +
                                " --quiet --out " + dir.File("t.json"),
                            "", kNoSearchPath);
  EXPECT_EQ(run.exit_code, 2) << run.err << run.out;
  ExpectOneLine(run.err);
  EXPECT_THAT(run.err, HasSubstr(dir.File("ghost.world") + ":4: "));
  EXPECT_THAT(run.err, HasSubstr("'model://ghost_table': model 'ghost_table' not found: searched " +
                                 dir.File("models") + " (--package-path, then GAZEBO_MODEL_PATH"));
  EXPECT_FALSE(std::filesystem::exists(dir.File("t.json")));
}

// libsdformat and assimp are opened only by a process that reads SDFormat or a mesh (the loader
// plugins, environment/plugin_loader.h): the dynamic loader's own record of what it loaded
// (LD_DEBUG=files) says which.
TEST(RobotFilesCli, LoaderLibrariesAreLoadedOnlyWhenTheirFilesAreRead) {
  const TempDir dir;
  std::ofstream(dir.File("box.sdf"))
      << "<?xml version=\"1.0\"?>\n<sdf version=\"1.8\"><model name=\"m\"><static>true</static>"
         "<link name=\"l\"><collision name=\"c\"><geometry><box><size>0.2 0.3 0.4</size></box>"
         "</geometry></collision></link></model></sdf>\n";
  auto loaded = [](const std::string& err, const std::string& library) {
    return err.find("file=" + library) != std::string::npos;
  };
  const std::vector<std::string> sdf = {"libsdformat", "libignition-math", "libclutterfly_sdformat"};
  const std::vector<std::string> mesh = {"libassimp", "libclutterfly_assimp"};
  for (const std::string& args : {std::string("--version"), std::string("courses"),
                                  std::string("env show forest")}) {
    const CliRun run = RunCli(args, "", "LD_DEBUG=files");
    EXPECT_EQ(run.exit_code, 0) << args << ": " << run.out;
    ASSERT_TRUE(loaded(run.err, "libc.so")) << args << ": no LD_DEBUG record: " << run.err;
    for (const std::string& library : sdf) EXPECT_FALSE(loaded(run.err, library)) << args << ": " << library;
    for (const std::string& library : mesh) EXPECT_FALSE(loaded(run.err, library)) << args << ": " << library;
  }
  const CliRun world = RunCli("env show " + dir.File("box.sdf"), "", "LD_DEBUG=files");
  EXPECT_EQ(world.exit_code, 0) << world.out;
  EXPECT_THAT(world.out, HasSubstr("m::l::c"));
  for (const std::string& library : sdf) EXPECT_TRUE(loaded(world.err, library)) << library;
  for (const std::string& library : mesh) EXPECT_FALSE(loaded(world.err, library)) << library;
  const CliRun obj = RunCli("env show " CLUTTERFLY_SOURCE_DIR "/data/meshes/ell.obj", "", "LD_DEBUG=files");
  EXPECT_EQ(obj.exit_code, 0) << obj.out;
  for (const std::string& library : mesh) EXPECT_TRUE(loaded(obj.err, library)) << library;
  for (const std::string& library : sdf) EXPECT_FALSE(loaded(obj.err, library)) << library;
}

// A plugin that cannot be loaded, or a library under a plugin's name that is not clutterfly's:
// exit 2, one line naming the file, the plugin and the reason; other formats are unaffected.
// LD_LIBRARY_PATH is searched before the program's RUNPATH, so these stand in for the real ones.
TEST(RobotFilesCli, AnUnloadableOrForeignLoaderPluginIsRefusedByName) {
  const TempDir dir;
  std::filesystem::create_directories(dir.File("plugins"));
  std::ofstream(dir.File("plugins/libclutterfly_sdformat.so")) << "not an ELF file\n";
  std::filesystem::copy_file(CLUTTERFLY_SDF_PLUGIN, dir.File("plugins/libclutterfly_assimp.so"));
  std::ofstream(dir.File("box.sdf"))
      << "<?xml version=\"1.0\"?>\n<sdf version=\"1.8\"><model name=\"m\"><link name=\"l\">"
         "<collision name=\"c\"><geometry><box><size>1 1 1</size></box></geometry></collision>"
         "</link></model></sdf>\n";
  const std::string env = "LD_LIBRARY_PATH=" + dir.File("plugins");
  const CliRun sdf = RunCli("env show " + dir.File("box.sdf"), "", env);
  EXPECT_EQ(sdf.exit_code, 2) << sdf.err << sdf.out;
  ExpectOneLine(sdf.err);
  EXPECT_THAT(sdf.err, HasSubstr(dir.File("box.sdf") + ": SDFormat files are read by the plugin "
                                 "libclutterfly_sdformat.so"));
  EXPECT_THAT(sdf.err, HasSubstr("which could not be loaded: "));
  const std::string obj = CLUTTERFLY_SOURCE_DIR "/data/meshes/ell.obj";
  const CliRun mesh = RunCli("env show " + obj, "", env);
  EXPECT_EQ(mesh.exit_code, 2) << mesh.err << mesh.out;
  ExpectOneLine(mesh.err);
  EXPECT_THAT(mesh.err, HasSubstr(obj + ": Mesh files are read by the plugin libclutterfly_assimp.so"));
  EXPECT_THAT(mesh.err, HasSubstr("has no clutterfly_assimp_abi or clutterfly_assimp_import"));
  const CliRun yaml = RunCli("env show forest", "", env);
  EXPECT_EQ(yaml.exit_code, 0) << yaml.err;
}

#if CLUTTERFLY_HAVE_PLANNER
// A Gazebo-style world (a model folder found through GAZEBO_MODEL_PATH, a ground plane): the
// plan is certified and `simulate` reads the same world again from the plan's record.
TEST(RobotFilesCli, PlansThroughAnSdfWorldAndSimulatesIt) {
  const TempDir dir;
  std::filesystem::create_directories(dir.File("models/pole"));
  std::ofstream(dir.File("models/pole/model.config"))
      << "<?xml version=\"1.0\"?>\n<model><name>pole</name><sdf version=\"1.8\">model.sdf</sdf></model>\n";
  std::ofstream(dir.File("models/pole/model.sdf"))
      << "<?xml version=\"1.0\"?>\n<sdf version=\"1.8\"><model name=\"pole\"><static>true</static>"
         "<link name=\"link\"><pose>0 0 0.5 0 0 0</pose><collision name=\"c\"><geometry><cylinder>"
         "<radius>0.05</radius><length>1.2</length></cylinder></geometry></collision></link></model></sdf>\n";
  std::ofstream(dir.File("poles.world"))
      << "<?xml version=\"1.0\"?>\n<sdf version=\"1.8\"><world name=\"w\">\n"
         "<include><uri>model://pole</uri><name>pole_a</name><pose>0.8 0.5 0 0 0 0</pose></include>\n"
         "<include><uri>model://pole</uri><name>pole_b</name><pose>1.2 0.2 0 0 0 0</pose></include>\n"
         "<model name=\"ground\"><static>true</static><link name=\"link\"><collision name=\"c\"><geometry>"
         "<plane><normal>0 0 1</normal><size>100 100</size></plane></geometry></collision></link></model>\n"
         "</world></sdf>\n";
  const std::string env = "GAZEBO_MODEL_PATH=" + dir.File("models");
  const CliRun plan = RunCli("plan " + dir.File("poles.world") +
                                 " --bounds 0,0,0,2,1,1 --start 0.1,0.5,0.5 --goal 1.9,0.5,0.5"
                                 " --quiet --out " + dir.File("t.json"),
                             "", env);
  ASSERT_EQ(plan.exit_code, 0) << plan.err << plan.out;
  const CliRun sim = RunCli("simulate " + dir.File("t.json") + " --quiet", "", env);
  EXPECT_EQ(sim.exit_code, 0) << sim.err << sim.out;
}
#endif

}  // namespace
}  // namespace clutterfly::cli
