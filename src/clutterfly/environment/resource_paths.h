#pragma once
/** @file
Where the files that robot and world descriptions point at are: `package://` (ROS), `model://`
(Gazebo, SDFormat), `file://` and plain paths, resolved the way ROS and Gazebo resolve them
(docs/environment_format.md, "URIs").

- `package://NAME/REST`: the package NAME is looked for in each folder of PackageSearchPath(),
  in order. A folder is the package if its package.xml names NAME (`<name>NAME</name>`), or, when
  it has no package.xml, if the folder itself is called NAME. Otherwise its sub-folders are
  crawled as rospack crawls ROS_PACKAGE_PATH: depth first in name order, not into hidden folders
  or folders holding CATKIN_IGNORE, COLCON_IGNORE or AMENT_IGNORE, not below a package (packages
  do not nest), at most kMaxCrawlDepth levels and kMaxCrawlEntries folder entries per search
  folder. The first package found wins; REST is taken inside it.
- `model://NAME/REST`: NAME/REST below the first folder of ModelSearchPath() that holds a NAME/
  folder (Gazebo's rule; no crawling), or REST inside a search folder that is itself called NAME.
- `file:///ABS` and absolute paths as they are; relative paths (and `file://rel`) against the
  folder of the file that names them.

The search folders: LoadOptions::package_paths first (the command line's --package-path), then
the environment: ROS_PACKAGE_PATH for packages; GAZEBO_MODEL_PATH, SDF_PATH,
IGN_GAZEBO_RESOURCE_PATH and GZ_SIM_RESOURCE_PATH for models (each a colon-separated list). The
environment is read on every call. */

#include <optional>
#include <string>
#include <vector>

#include "clutterfly/environment/load_options.h"

namespace clutterfly::environment {

/** How deep below a search folder a package is looked for (folders). */
inline constexpr int kMaxCrawlDepth = 8;

/** How many folder entries one crawl of one search folder reads at most (bounds the time spent
in a search folder such as `/`). */
inline constexpr int kMaxCrawlEntries = 200000;

/** options.package_paths, then the entries of ROS_PACKAGE_PATH (empty entries dropped). */
[[nodiscard]] std::vector<std::string> PackageSearchPath(const LoadOptions& options);

/** options.package_paths, then the entries of GAZEBO_MODEL_PATH, SDF_PATH,
IGN_GAZEBO_RESOURCE_PATH and GZ_SIM_RESOURCE_PATH (empty entries dropped). */
[[nodiscard]] std::vector<std::string> ModelSearchPath(const LoadOptions& options);

/** The package name a folder's package.xml declares (its `<name>`), or nothing if the folder has
no readable package.xml with a name. */
[[nodiscard]] std::optional<std::string> PackageXmlName(const std::string& folder);

/** The folder of package `name` (rules above) below the `search` folders, or nothing. */
[[nodiscard]] std::optional<std::string> FindPackage(const std::string& name,
                                                     const std::vector<std::string>& search);

/** The folder of Gazebo model `name` (rules above) in the `search` folders, or nothing. */
[[nodiscard]] std::optional<std::string> FindModel(const std::string& name,
                                                   const std::vector<std::string>& search);

/** The path of the file `uri` names (rules above). `base_directory` is the folder of the file
that holds the URI; `requester` says who asks, "FILE[:LINE]: ELEMENT" (it starts every message).
The returned path exists.
@throws std::invalid_argument "REQUESTER: URI: ..." if the URI is empty or malformed (no package
or model name), its scheme is not one of package, model, file, the package or model is not found
(the message lists every folder searched, or says that none was given and which variables were
read), or the file it names does not exist (the message gives the path it looked at). */
[[nodiscard]] std::string ResolveResourceUri(const std::string& uri,
                                             const std::string& base_directory,
                                             const LoadOptions& options,
                                             const std::string& requester);

}  // namespace clutterfly::environment
