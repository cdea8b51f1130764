#pragma once
/** @file
OctoMap maps (.bt binary trees and .ot full trees) as environments.

The files are read by a reader of the published format written here, not by liboctomap's:
liboctomap prints to stderr on bad input (fprintf in its templates, which a library must not do
and cannot silence) and does not check its stream while it reads a tree, so a truncated .bt
loads as a partial map with no error, which would be a hole in the certificate. This reader
checks every byte it reads, the tree depth (16) and the node count the header states, and names
the file in every error. The tests compare it cell by cell with liboctomap on trees liboctomap
wrote.

Formats (OctoMap 1.9):
- .bt: "# Octomap OcTree binary file", header lines (id OcTree, size N, res R) up to "data", then
  the tree depth first, two bytes per inner node holding 2 bits per child (child i in bits 2i,
  2i+1 of byte i / 4: neither unknown, the low bit alone a free leaf, the high bit alone an
  occupied leaf, both an inner node), then
  the inner children in order. The occupancy is the writer's maximum-likelihood decision.
- .ot: "# Octomap OcTree file", the same header (id OcTree, ColorOcTree or OcTreeStamped), then
  per node its value (the log-odds as a float; ColorOcTree adds 3 colour bytes; OcTreeStamped
  writes no time stamp) and one byte of child flags, children depth first. A leaf is occupied when
  its log-odds is >= 0 (probability 0.5, liboctomap's default threshold; the file does not store
  the threshold its writer used).

Child i of a node covers the half of the node with x, y, z offset bits i & 1, i & 2, i & 4;
the root (depth 0) covers keys [0, 65536) per axis, key k being [(k - 32768) res, (k - 32767)
res). Leaves may be pruned (larger than one voxel).

The map becomes a grid of voxels of edge res over the bounding box of its leaves (free and
occupied, as OctoMap's getMetricMinMax()): cells inside a free leaf are free, inside an
occupied leaf occupied, and cells in no leaf are unknown (occupied unless options.unknown is
kFree). That block is the default bounds. options.voxel_size does not apply (the map has its
resolution). */

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/environment/environment.h"
#include "clutterfly/environment/load_options.h"
#include "clutterfly/environment/occupancy.h"

namespace clutterfly::environment {

/** One leaf of an OctoMap tree: keys [key, key + 2^(16 - depth)) per axis. */
struct OctoMapLeaf {
  Eigen::Vector3i key;
  int depth{16};
  bool occupied{false};
};

/** A parsed tree. */
struct OctoMapTree {
  /** The header's id ("OcTree", "ColorOcTree", "OcTreeStamped"). */
  std::string id;
  /** Voxel edge (metres). */
  double resolution{0.1};
  /** Nodes read (the header's size). */
  std::int64_t nodes{0};
  std::vector<OctoMapLeaf> leaves;
};

/** Parses a .bt (`binary` true) or .ot file's bytes; `source_name` names it in messages.
@throws std::invalid_argument "FILE: ..." for a wrong first line, a missing or bad header
field (id, res, size), an unsupported tree type, truncated data, a node below depth 16, a node
count that differs from the header's, a non-finite log-odds, or bytes after the tree. */
[[nodiscard]] OctoMapTree ParseOctoMap(const std::string& bytes, bool binary,
                                       const std::string& source_name);

/** The tree's voxels over the bounding box of its leaves (see the file comment).
@throws std::invalid_argument naming `what` if the tree has no leaf or the block exceeds
kMaxGridCells. */
[[nodiscard]] OccupancyGrid OctoMapGrid(const std::string& what, const OctoMapTree& tree);

/** A .bt or .ot file as an environment (OctoMapGrid(), then OccupancyEnvironment()).
@throws std::invalid_argument "FILE: ..." as ParseOctoMap() and OctoMapGrid(), or if the file
cannot be read. */
[[nodiscard]] Environment LoadOctoMapEnvironment(const std::string& path,
                                                 const LoadOptions& options = {});

}  // namespace clutterfly::environment
