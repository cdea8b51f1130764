#include "clutterfly/geometry/aabb_tree.h"

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <string>

namespace clutterfly::geometry {

AabbTree::AabbTree(const std::vector<Eigen::AlignedBox3d>& boxes, int leaf_size)
    : boxes_(boxes) {
  if (leaf_size < 1) {
    throw std::invalid_argument("AabbTree: leaf_size is " + std::to_string(leaf_size) +
                                "; expected >= 1");
  }
  std::vector<Eigen::Vector3d> centers(boxes_.size());
  for (size_t i = 0; i < boxes_.size(); ++i) {
    const Eigen::AlignedBox3d& b = boxes_[i];
    if (!b.min().allFinite() || !b.max().allFinite() ||
        !(b.min().array() <= b.max().array()).all()) {
      throw std::invalid_argument("AabbTree: box " + std::to_string(i) +
                                  " is not finite or has min > max");
    }
    centers[i] = b.center();
  }
  items_.resize(boxes_.size());
  std::iota(items_.begin(), items_.end(), 0);
  if (boxes_.empty()) return;
  nodes_.reserve(2 * boxes_.size() / leaf_size + 2);
  Build(0, size(), leaf_size, &centers);
}

int AabbTree::Build(int begin, int end, int leaf_size, std::vector<Eigen::Vector3d>* centers) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.push_back(Node{});
  Eigen::AlignedBox3d box, spread;
  for (int k = begin; k < end; ++k) {
    box.extend(boxes_[items_[k]]);
    spread.extend((*centers)[items_[k]]);
  }
  nodes_[id].box = box;
  nodes_[id].begin = begin;
  nodes_[id].end = end;
  if (end - begin <= leaf_size) return id;
  int axis = 0;
  spread.sizes().maxCoeff(&axis);
  const int mid = begin + (end - begin) / 2;
  const auto& c = *centers;
  std::nth_element(items_.begin() + begin, items_.begin() + mid, items_.begin() + end,
                   [&](int a, int b) {
                     return c[a][axis] < c[b][axis] || (c[a][axis] == c[b][axis] && a < b);
                   });
  const int left = Build(begin, mid, leaf_size, centers);
  const int right = Build(mid, end, leaf_size, centers);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

std::vector<int> AabbTree::Intersecting(const Eigen::AlignedBox3d& query) const {
  std::vector<int> out;
  ForEachIntersecting(query, [&](int i) { out.push_back(i); });
  std::sort(out.begin(), out.end());
  return out;
}

int AabbTree::CountIntersecting(const Eigen::AlignedBox3d& query) const {
  if (nodes_.empty()) return 0;
  int count = 0;
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (!Meets(n.box, query)) continue;
    if (query.contains(n.box)) {
      count += n.count();
    } else if (n.leaf()) {
      for (int k = n.begin; k < n.end; ++k) count += Meets(boxes_[items_[k]], query);
    } else {
      stack[top++] = n.right;
      stack[top++] = n.left;
    }
  }
  return count;
}

}  // namespace clutterfly::geometry
