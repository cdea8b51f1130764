#pragma once
/** @file
RegionSet files (JSON), so planning can reuse regions. Schema (docs/regions.md has an example):

  {"format": "clutterfly-regions", "version": 1, "min_overlap_depth": 1e-4,
   "regions": [{"A": [[ax, ay, az], ...], "b": [...],
                "ellipsoid": {"C": [[...], [...], [...]], "d": [x, y, z]},
                "seed": [x, y, z], "seed_kind": "start"}, ...],
   "overlaps": [{"a": 0, "b": 1, "point": [x, y, z], "depth": 0.05}, ...]}

Units: metres. Rows of A are unit outward normals. "overlaps" is written for readers of the
file; on loading, the intersection graph is recomputed from the regions (it is derived data),
and "overlaps" only has to be an array of objects if present. Numbers are written as the
shortest decimals that read back to the same doubles; on loading, HPolytope normalizes every row
of A again, which in floating point can move a row (and its b) by a few units in the last place,
so a loaded RegionSet matches the saved one to about 1e-15 in its faces and exactly elsewhere. */

#include <string>

#include "clutterfly/regions/region_set.h"

namespace clutterfly::regions {

/** The "format" value of a RegionSet file. */
inline constexpr const char* kRegionSetFormat = "clutterfly-regions";
/** The "version" this code writes and reads. */
inline constexpr int kRegionSetVersion = 1;

/** Writes `set` to `path` atomically: a fresh temporary file in the same folder (mkstemp),
written, flushed to disk (fsync), then renamed over `path`. A failure never leaves a partial
file, and an existing `path` is then left as it was.
@throws std::runtime_error naming the path and the system's reason (missing folder, no
permission, disk full). */
void SaveRegionSet(const std::string& path, const RegionSet& set);

/** JSON text of `set` (what SaveRegionSet() writes). */
std::string RegionSetToJson(const RegionSet& set);

/** Reads a file written by SaveRegionSet().
@throws std::invalid_argument "PATH: cannot open the regions file (REASON)" if it cannot be read,
and as RegionSetFromJson() with the path as the source. */
[[nodiscard]] RegionSet LoadRegionSet(const std::string& path);

/** Parses RegionSet JSON text; `source` names it in messages.
@throws std::invalid_argument "SOURCE: FIELD: expected WHAT, got WHAT WAS THERE" (FIELD like
"regions[3].b[2]") on malformed JSON (with the parser's byte position), a wrong "format" or
"version", a missing, unknown or mistyped field, rows of A and entries of b that disagree in
number, an empty region list entry, non-finite numbers, a zero row of A, an unknown seed_kind, a
shape matrix C that is not symmetric positive definite, or an ellipsoid or seed outside its
polytope (by more than 1e-7 m). */
[[nodiscard]] RegionSet RegionSetFromJson(const std::string& text,
                                          const std::string& source = "<string>");

}  // namespace clutterfly::regions
