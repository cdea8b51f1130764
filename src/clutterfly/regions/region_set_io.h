#pragma once
/** @file
RegionSet files (JSON), so planning can reuse regions. Schema in docs/regions.md:

  {"format": "clutterfly-regions", "version": 1, "min_overlap_depth": 1e-4,
   "regions": [{"A": [[ax, ay, az], ...], "b": [...], "ellipsoid": {"C": [[...],[...],[...]],
                "d": [x, y, z]}, "seed": [x, y, z], "seed_kind": "start"}, ...],
   "overlaps": [{"a": 0, "b": 1, "point": [x, y, z], "depth": 0.05}, ...]}

"overlaps" is written for readers; on loading, the intersection graph is recomputed from the
regions (it is derived data). Units: metres. */

#include <string>

#include "clutterfly/regions/region_set.h"

namespace clutterfly::regions {

/** Writes `set` to `path` atomically (a temporary file in the same folder, then a rename): a
failure never leaves a partial file. @throws std::runtime_error naming the path on I/O failure. */
void SaveRegionSet(const std::string& path, const RegionSet& set);

/** JSON text of `set` (as SaveRegionSet() writes it). */
std::string RegionSetToJson(const RegionSet& set);

/** Reads a file written by SaveRegionSet().
@throws std::invalid_argument naming the file, the field (e.g. "regions[3].b") and what was
expected, on malformed JSON, a wrong format tag, missing or mistyped fields, sizes that disagree,
non-finite numbers, or an ellipsoid that is not positive definite. */
[[nodiscard]] RegionSet LoadRegionSet(const std::string& path);

/** As LoadRegionSet() from JSON text; `source` names it in messages. */
[[nodiscard]] RegionSet RegionSetFromJson(const std::string& text,
                                          const std::string& source = "<string>");

}  // namespace clutterfly::regions
