#include "clutterfly/regions/region_set.h"

#include <algorithm>
#include <stdexcept>

namespace clutterfly::regions {

RegionSet::RegionSet(std::vector<Region> regions, double min_overlap_depth)
    : regions_(std::move(regions)),
      min_overlap_depth_(min_overlap_depth),
      neighbors_(regions_.size()) {
  const int n = static_cast<int>(regions_.size());
  // Bounding boxes first: most pairs are told apart without an LP.
  std::vector<Eigen::AlignedBox3d> boxes(n);
  for (int i = 0; i < n; ++i) boxes[i] = regions_[i].polytope.BoundingBox();
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if (!boxes[i].intersects(boxes[j])) continue;
      const geometry::HPolytope both = regions_[i].polytope.Intersection(regions_[j].polytope);
      const geometry::HPolytope::Ball ball = both.ChebyshevBall();
      if (ball.radius > min_overlap_depth) {
        overlaps_.push_back(RegionOverlap{i, j, ball.center, ball.radius});
        neighbors_[i].push_back(j);
        neighbors_[j].push_back(i);
      }
    }
  }
  for (auto& list : neighbors_) std::sort(list.begin(), list.end());
}

bool RegionSet::Overlap(int i, int j) const {
  const std::vector<int>& list = neighbors_.at(i);
  return std::binary_search(list.begin(), list.end(), j);
}

std::vector<int> RegionSet::RegionsContaining(const Eigen::Vector3d& x, double tol) const {
  std::vector<int> out;
  for (int i = 0; i < size(); ++i) {
    if (regions_[i].polytope.Contains(x, tol)) out.push_back(i);
  }
  return out;
}

}  // namespace clutterfly::regions
