#include "run_cli.h"

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#ifndef CLUTTERFLY_CLI
#error "CLUTTERFLY_CLI must name the clutterfly binary"
#endif

namespace clutterfly::cli::testing {

TempDir::TempDir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "clutterfly-cli-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  path_ = pattern;
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

CliRun RunCli(const std::string& args, const std::string& working_dir, const std::string& env) {
  TempDir scratch;
  const std::string out = scratch.File("stdout");
  const std::string err = scratch.File("stderr");
  std::string command;
  if (!working_dir.empty()) command = "cd '" + working_dir + "' && ";
  command += "OPENBLAS_NUM_THREADS=1 " + env + " '" + std::string(CLUTTERFLY_CLI) + "' " + args + " >'" + out +
             "' 2>'" + err + "' </dev/null";
  const int status = std::system(command.c_str());
  CliRun run;
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.out = Slurp(out);
  run.err = Slurp(err);
  return run;
}

}  // namespace clutterfly::cli::testing
