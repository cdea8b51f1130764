#pragma once
// Runs the built `clutterfly` binary (path from the CLUTTERFLY_CLI compile definition) and
// captures its exit code, stdout and stderr.

#include <string>

namespace clutterfly::cli::testing {

struct CliRun {
  int exit_code{-1};
  std::string out;
  std::string err;
};

/** Runs `ENV clutterfly ARGS` through /bin/sh (ARGS and ENV are shell text, ENV e.g.
"CLUTTERFLY_ASSETS_DIR=/x") in `working_dir` (empty: current). */
CliRun RunCli(const std::string& args, const std::string& working_dir = "",
              const std::string& env = "");

/** A fresh temporary folder, removed on destruction. */
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

/** Whole file, or "" if missing. */
std::string Slurp(const std::string& path);

}  // namespace clutterfly::cli::testing

namespace clutterfly::cli {
// What every CLI test uses, by its short name.
using testing::CliRun;
using testing::RunCli;
using testing::Slurp;
using testing::TempDir;
}  // namespace clutterfly::cli
