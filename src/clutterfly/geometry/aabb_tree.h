#pragma once
/** @file
A static bounding-volume hierarchy over axis-aligned boxes (an AABB tree), built once and never
changed: the spatial index of the obstacle sets (regions/iris.h) that lets region growth and
segmentation touch only the obstacles near the region or route instead of all of them.

Construction: top-down median split. A node's items are split at the median of their box
centres along the longest axis of the centres' bounding box (std::nth_element, ties broken by
item index, so the tree is a pure function of the boxes), until a node holds at most
`leaf_size` items. O(n log n) time, 2n / leaf_size nodes, items stored in one permuted array so
a leaf's items are contiguous. Each node keeps the union box of its items' boxes.

Why a hand-written tree: the queries the planner needs are (a) all boxes meeting a box or a
point, and (b) a best-first traversal under a caller's lower bound (IRIS's nearest-first order in
the metric of an ellipsoid, with subtrees cut off by the caller's planes and boxes). FCL's
broadphase managers (libfcl-dev) answer (a) over their own collision objects but expose no node
boxes for (b); (b) is the one IRIS needs. A static median-split tree is short, has
no dynamic-update cost, and its node boxes are plain data the caller can bound against. The
choice against a uniform grid is in docs/regions.md (obstacles of very different sizes, walls
and voxels in one map, make a grid's cell size wrong for one of them).

Every query is exact on the closed boxes (a box touching the query counts), with no tolerance.
Immutable after construction, so one tree may be shared by threads. */

#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace clutterfly::geometry {

class AabbTree {
 public:
  struct Node {
    Eigen::AlignedBox3d box;
    /** Internal node: children `left` and `right` (node indices). Leaf: left = right = -1.
    Either way the node's items are items()[begin, end). */
    int left{-1};
    int right{-1};
    int begin{0};
    int end{0};
    bool leaf() const { return left < 0; }
    int count() const { return end - begin; }
  };

  AabbTree() = default;
  /** Builds the tree over `boxes` (item i is boxes[i]).
  @throws std::invalid_argument if leaf_size < 1, or a box is not finite or has min > max
  (naming its index). */
  explicit AabbTree(const std::vector<Eigen::AlignedBox3d>& boxes, int leaf_size = 4);

  int size() const { return static_cast<int>(boxes_.size()); }
  bool empty() const { return boxes_.empty(); }
  int num_nodes() const { return static_cast<int>(nodes_.size()); }
  /** The root is node 0 (when the tree is not empty). */
  const Node& node(int i) const { return nodes_[i]; }
  /** Item indices, permuted so that every node's items are items()[begin, end). */
  const std::vector<int>& items() const { return items_; }
  const Eigen::AlignedBox3d& box(int item) const { return boxes_[item]; }

  /** Calls f(item) for every item whose closed box meets the closed box `query`, in tree
  order. */
  template <class F>
  void ForEachIntersecting(const Eigen::AlignedBox3d& query, F&& f) const {
    if (nodes_.empty()) return;
    int stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes_[stack[--top]];
      if (!Meets(n.box, query)) continue;
      if (n.leaf()) {
        for (int k = n.begin; k < n.end; ++k) {
          if (Meets(boxes_[items_[k]], query)) f(items_[k]);
        }
      } else {
        stack[top++] = n.right;
        stack[top++] = n.left;
      }
    }
  }

  /** The items whose boxes meet `query`, ascending. */
  std::vector<int> Intersecting(const Eigen::AlignedBox3d& query) const;
  /** How many items' boxes meet `query` (whole subtrees inside it counted at once). */
  int CountIntersecting(const Eigen::AlignedBox3d& query) const;

  /** Closed boxes meet (share at least one point). */
  static bool Meets(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
    return (a.min().array() <= b.max().array()).all() && (b.min().array() <= a.max().array()).all();
  }

 private:
  int Build(int begin, int end, int leaf_size, std::vector<Eigen::Vector3d>* centers);

  std::vector<Eigen::AlignedBox3d> boxes_;
  std::vector<int> items_;
  std::vector<Node> nodes_;
};

}  // namespace clutterfly::geometry
