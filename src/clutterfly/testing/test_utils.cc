#include "clutterfly/testing/test_utils.h"

#include <stdlib.h>

#include <algorithm>
#include <filesystem>
#include <system_error>

namespace clutterfly::testing {

TempDirectory::TempDirectory(std::string_view prefix) {
  std::string pattern =
      (std::filesystem::temp_directory_path() / (std::string(prefix) + "-XXXXXX")).string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    throw std::runtime_error("TempDirectory: mkdtemp failed for '" + pattern + "'");
  }
  path_ = pattern;
}

TempDirectory::~TempDirectory() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::vector<std::string> TempDirectory::Entries() const {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(path_)) {
    names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace clutterfly::testing
