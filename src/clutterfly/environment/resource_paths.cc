#include "clutterfly/environment/resource_paths.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include <tinyxml.h>

namespace clutterfly::environment {
namespace {

namespace fs = std::filesystem;

void AppendVariable(const char* variable, std::vector<std::string>* folders) {
  const char* value = std::getenv(variable);
  if (value == nullptr) return;
  const std::string text = value;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    std::size_t end = text.find(':', begin);
    if (end == std::string::npos) end = text.size();
    if (end > begin) folders->push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
}

bool IsDirectory(const fs::path& path) {
  std::error_code error;
  return fs::is_directory(path, error);
}

bool Exists(const fs::path& path) {
  std::error_code error;
  return fs::exists(path, error);
}

// The name a folder answers to as a package: its package.xml's <name>, else the folder's name.
std::string PackageNameOf(const fs::path& folder, bool* has_manifest) {
  *has_manifest = Exists(folder / "package.xml");
  if (*has_manifest) {
    const std::optional<std::string> name = PackageXmlName(folder.string());
    return name ? *name : std::string();
  }
  return folder.lexically_normal().filename().string().empty()
             ? folder.lexically_normal().parent_path().filename().string()
             : folder.lexically_normal().filename().string();
}

bool Ignored(const fs::path& folder) {
  const std::string name = folder.filename().string();
  if (!name.empty() && name[0] == '.') return true;
  return Exists(folder / "CATKIN_IGNORE") || Exists(folder / "COLCON_IGNORE") ||
         Exists(folder / "AMENT_IGNORE");
}

// Depth-first crawl below `folder` (not the folder itself), in name order.
std::optional<std::string> Crawl(const std::string& name, const fs::path& folder, int depth,
                                 int* entries) {
  if (depth >= kMaxCrawlDepth) return std::nullopt;
  std::vector<fs::path> children;
  std::error_code error;
  for (fs::directory_iterator it(folder, fs::directory_options::skip_permission_denied, error), end;
       !error && it != end; it.increment(error)) {
    if (++*entries > kMaxCrawlEntries) break;
    std::error_code type_error;
    if (it->is_directory(type_error)) children.push_back(it->path());
  }
  std::sort(children.begin(), children.end());
  for (const fs::path& child : children) {
    if (Ignored(child)) continue;
    bool has_manifest = false;
    if (PackageNameOf(child, &has_manifest) == name) return child.string();
    if (has_manifest) continue;  // packages do not nest
    if (*entries > kMaxCrawlEntries) return std::nullopt;
    if (auto found = Crawl(name, child, depth + 1, entries)) return found;
  }
  return std::nullopt;
}

std::string JoinFolders(const std::vector<std::string>& folders) {
  std::string text;
  for (const std::string& f : folders) text += (text.empty() ? "" : ", ") + f;
  return text;
}

std::string SearchedText(const std::vector<std::string>& folders, const char* variables) {
  if (folders.empty()) {
    return std::string("no folder to search (--package-path not given, ") + variables +
           " unset or empty); expected the folder that holds it given with --package-path";
  }
  std::string text = "searched " + JoinFolders(folders) + " (--package-path, then " + variables +
                     "); expected it there";
  return text;
}

}  // namespace

std::vector<std::string> PackageSearchPath(const LoadOptions& options) {
  std::vector<std::string> folders = options.package_paths;
  AppendVariable("ROS_PACKAGE_PATH", &folders);
  return folders;
}

std::vector<std::string> ModelSearchPath(const LoadOptions& options) {
  std::vector<std::string> folders = options.package_paths;
  for (const char* v : {"GAZEBO_MODEL_PATH", "SDF_PATH", "IGN_GAZEBO_RESOURCE_PATH",
                        "GZ_SIM_RESOURCE_PATH"}) {
    AppendVariable(v, &folders);
  }
  return folders;
}

std::optional<std::string> PackageXmlName(const std::string& folder) {
  TiXmlDocument xml;
  if (!xml.LoadFile((fs::path(folder) / "package.xml").string())) return std::nullopt;
  const TiXmlElement* package = xml.FirstChildElement("package");
  if (package == nullptr) return std::nullopt;
  const TiXmlElement* name = package->FirstChildElement("name");
  if (name == nullptr || name->GetText() == nullptr) return std::nullopt;
  std::string text = name->GetText();
  const auto not_space = [](unsigned char c) { return !std::isspace(c); };
  text.erase(text.begin(), std::find_if(text.begin(), text.end(), not_space));
  text.erase(std::find_if(text.rbegin(), text.rend(), not_space).base(), text.end());
  if (text.empty()) return std::nullopt;
  return text;
}

std::optional<std::string> FindPackage(const std::string& name,
                                       const std::vector<std::string>& search) {
  for (const std::string& folder : search) {
    if (!IsDirectory(folder)) continue;
    bool has_manifest = false;
    if (PackageNameOf(folder, &has_manifest) == name) return folder;
    if (has_manifest) continue;
    int entries = 0;
    if (auto found = Crawl(name, folder, 0, &entries)) return found;
  }
  return std::nullopt;
}

std::optional<std::string> FindModel(const std::string& name,
                                     const std::vector<std::string>& search) {
  for (const std::string& folder : search) {
    if (!IsDirectory(folder)) continue;
    if (IsDirectory(fs::path(folder) / name)) return (fs::path(folder) / name).string();
    const fs::path normal = fs::path(folder).lexically_normal();
    const std::string own = normal.filename().empty() ? normal.parent_path().filename().string()
                                                      : normal.filename().string();
    if (own == name) return folder;
  }
  return std::nullopt;
}

std::string ResolveResourceUri(const std::string& uri, const std::string& base_directory,
                               const LoadOptions& options, const std::string& requester) {
  const std::string prefix = requester + ": '" + uri + "': ";
  if (uri.empty()) throw std::invalid_argument(requester + ": empty URI; expected a file path or URI");
  fs::path path;
  const std::size_t scheme_end = uri.find("://");
  if (scheme_end == std::string::npos) {
    path = fs::path(uri);
    if (path.is_relative()) path = fs::path(base_directory) / path;
  } else {
    const std::string scheme = uri.substr(0, scheme_end);
    const std::string rest = uri.substr(scheme_end + 3);
    if (scheme == "file") {
      path = fs::path(rest);
      if (path.is_relative()) path = fs::path(base_directory) / path;
    } else if (scheme == "package" || scheme == "model") {
      const std::size_t slash = rest.find('/');
      const std::string name = rest.substr(0, slash);
      const std::string inside = slash == std::string::npos ? std::string() : rest.substr(slash + 1);
      if (name.empty()) {
        throw std::invalid_argument(prefix + "no " + scheme + " name; expected " + scheme +
                                    "://NAME/PATH");
      }
      const bool package = scheme == "package";
      const std::vector<std::string> search =
          package ? PackageSearchPath(options) : ModelSearchPath(options);
      const std::optional<std::string> folder =
          package ? FindPackage(name, search) : FindModel(name, search);
      if (!folder) {
        throw std::invalid_argument(
            prefix + (package ? "package '" : "model '") + name + "' not found: " +
            SearchedText(search, package ? "ROS_PACKAGE_PATH"
                                         : "GAZEBO_MODEL_PATH, SDF_PATH, IGN_GAZEBO_RESOURCE_PATH, "
                                           "GZ_SIM_RESOURCE_PATH"));
      }
      path = inside.empty() ? fs::path(*folder) : fs::path(*folder) / inside;
      if (!Exists(path)) {
        throw std::invalid_argument(prefix + (package ? "package '" : "model '") + name +
                                    "' is " + *folder + " but it has no '" + inside +
                                    "' (looked at " + path.string() + ")");
      }
      return path.string();
    } else {
      throw std::invalid_argument(prefix + "unknown URI scheme '" + scheme +
                                  "://'; expected package://, model://, file:// or a path");
    }
  }
  if (!Exists(path)) {
    throw std::invalid_argument(prefix + "no such file (looked at " + path.string() + ")");
  }
  return path.string();
}

}  // namespace clutterfly::environment
