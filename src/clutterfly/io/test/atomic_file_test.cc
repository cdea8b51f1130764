#include "clutterfly/io/atomic_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/io/crazyswarm_csv.h"
#include "clutterfly/io/poly4d.h"
#include "clutterfly/io/trajectory_json.h"
#include "clutterfly/testing/test_utils.h"
#include "random_trajectory.h"

namespace clutterfly::io {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using clutterfly::testing::TempDirectory;
using testing::RandomTrajectory;

TEST(AtomicFileTest, WritesAndReplaces) {
  TempDirectory dir;
  const std::string path = dir.File("a.txt");
  WriteFileAtomically(path, "first");
  EXPECT_EQ(ReadFile(path), "first");
  WriteFileAtomically(path, std::string("sec\0nd", 6));
  EXPECT_EQ(ReadFile(path), std::string("sec\0nd", 6));
  EXPECT_THAT(dir.Entries(), ElementsAre("a.txt"));  // no temporary left behind
}

TEST(AtomicFileTest, MissingFolderIsAFileErrorAndWritesNothing) {
  TempDirectory dir;
  const std::string path = dir.File("no-such-folder/a.txt");
  try {
    WriteFileAtomically(path, "x");
    FAIL() << "expected FileError";
  } catch (const FileError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr("No such file or directory"));
  }
  EXPECT_TRUE(dir.Entries().empty());
}

TEST(AtomicFileTest, PathNamingAFolderIsRejected) {
  TempDirectory dir;
  EXPECT_THROW(WriteFileAtomically(dir.path() + "/", "x"), FileError);
  try {
    WriteFileAtomically(dir.path(), "x");  // rename onto an existing folder fails
    FAIL() << "expected FileError";
  } catch (const FileError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot write"));
  }
  EXPECT_TRUE(dir.Entries().empty());
}

TEST(AtomicFileTest, ThrowingWriterLeavesOldFileAndNoTemporary) {
  TempDirectory dir;
  const std::string path = dir.File("log.bin");
  WriteFileAtomically(path, "old");
  std::string temp_seen;
  EXPECT_THROW(WriteFileAtomicallyWith(path,
                                       [&](const std::string& temp) {
                                         temp_seen = temp;
                                         // Half a file, then failure.
                                         WriteFileAtomically(temp, "partial");
                                         throw std::invalid_argument("bad value half way");
                                       }),
               std::invalid_argument);
  EXPECT_FALSE(temp_seen.empty());
  EXPECT_EQ(temp_seen.rfind(dir.path() + "/", 0), 0u) << "temporary must sit beside the target";
  EXPECT_EQ(ReadFile(path), "old");
  EXPECT_THAT(dir.Entries(), ElementsAre("log.bin"));
}

TEST(AtomicFileTest, ReadFileErrorsNameThePath) {
  TempDirectory dir;
  try {
    (void)ReadFile(dir.File("missing.json"));
    FAIL();
  } catch (const FileError& e) {
    EXPECT_THAT(e.what(), HasSubstr("missing.json"));
  }
  try {
    (void)ReadFile(dir.path());
    FAIL();
  } catch (const FileError& e) {
    EXPECT_THAT(e.what(), HasSubstr("is a folder"));
  }
}

// Every writer validates before touching the disk: a failing write leaves neither a new file
// nor a changed old one.
TEST(AtomicFileTest, FailingExportsLeaveNoPartialFile) {
  TempDirectory dir;
  const auto degree9 = RandomTrajectory(3, 9, 4, 1);
  EXPECT_THROW(WriteCrazyswarmCsv(dir.File("t.csv"), degree9), std::invalid_argument);
  EXPECT_THROW(WritePoly4d(dir.File("t.bin"), RandomTrajectory(40, 5, 4, 2)), std::invalid_argument);
  TrajectoryRecord bad;
  bad.trajectory = RandomTrajectory(2, 5, 4, 3);
  bad.piece_regions = {1, 2, 3};  // wrong count
  EXPECT_THROW(WriteTrajectoryJson(dir.File("t.json"), bad), std::invalid_argument);
  EXPECT_TRUE(dir.Entries().empty());

  WriteFileAtomically(dir.File("t.csv"), "previous");
  EXPECT_THROW(WriteCrazyswarmCsv(dir.File("t.csv"), degree9), std::invalid_argument);
  EXPECT_EQ(ReadFile(dir.File("t.csv")), "previous");
  EXPECT_THAT(dir.Entries(), ElementsAre("t.csv"));
}

}  // namespace
}  // namespace clutterfly::io
