#include "clutterfly/io/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace clutterfly::io {
namespace {

std::string Reason() { return std::strerror(errno); }

// Creates an empty temporary file beside `path` and returns its name and descriptor.
std::pair<std::string, int> MakeTemporary(const std::string& path) {
  const std::filesystem::path target(path);
  if (target.filename().empty()) {
    throw FileError("cannot write '" + path + "': the path names a folder, expected a file name");
  }
  std::filesystem::path folder = target.parent_path();
  if (folder.empty()) folder = ".";
  const std::string pattern =
      (folder / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
  std::vector<char> name(pattern.begin(), pattern.end());
  name.push_back('\0');
  const int fd = ::mkstemp(name.data());
  if (fd < 0) {
    throw FileError("cannot write '" + path + "': cannot create a file in '" + folder.string() +
                    "': " + Reason());
  }
  // mkstemp creates 0600; give the file the permissions a normal create would (0666 & ~umask).
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::fchmod(fd, 0666 & ~mask);
  return {std::string(name.data()), fd};
}

void Commit(const std::string& temp, const std::string& path) {
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    const std::string reason = Reason();
    std::remove(temp.c_str());
    throw FileError("cannot write '" + path + "': rename failed: " + reason);
  }
}

}  // namespace

void WriteFileAtomically(const std::string& path, std::string_view contents) {
  auto [temp, fd] = MakeTemporary(path);
  const char* data = contents.data();
  size_t left = contents.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string reason = Reason();
      ::close(fd);
      std::remove(temp.c_str());
      throw FileError("cannot write '" + path + "': " + reason);
    }
    data += n;
    left -= static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 && errno != EINVAL) {
    const std::string reason = Reason();
    ::close(fd);
    std::remove(temp.c_str());
    throw FileError("cannot write '" + path + "': " + reason);
  }
  if (::close(fd) != 0) {
    const std::string reason = Reason();
    std::remove(temp.c_str());
    throw FileError("cannot write '" + path + "': " + reason);
  }
  Commit(temp, path);
}

void WriteFileAtomicallyWith(const std::string& path,
                             const std::function<void(const std::string& temp_path)>& write) {
  auto [temp, fd] = MakeTemporary(path);
  ::close(fd);
  try {
    write(temp);
  } catch (...) {
    std::remove(temp.c_str());
    throw;
  }
  struct stat st {};
  if (::stat(temp.c_str(), &st) != 0) {
    throw FileError("cannot write '" + path + "': the writer left no file");
  }
  Commit(temp, path);
}

std::string ReadFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw FileError("cannot read '" + path + "': it is a folder, expected a file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError("cannot read '" + path + "': " + Reason());
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw FileError("cannot read '" + path + "': read error");
  return buffer.str();
}

}  // namespace clutterfly::io
