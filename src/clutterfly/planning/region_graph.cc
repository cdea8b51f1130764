#include "clutterfly/planning/region_graph.h"

#include <algorithm>
#include <deque>
#include <stdexcept>

namespace clutterfly::planning {

bool RegionGraph::Adjacent(int i, int j) const {
  if (i == j) return true;
  const std::vector<int>& n = neighbors.at(i);
  return std::binary_search(n.begin(), n.end(), j);
}

std::vector<int> RegionsContainingPoint(const std::vector<geometry::HPolytope>& regions,
                                        const Eigen::Vector3d& x, double margin) {
  std::vector<int> out;
  for (int r = 0; r < static_cast<int>(regions.size()); ++r) {
    if (regions[r].num_faces() == 0 || regions[r].MaxViolation(x) <= -margin) out.push_back(r);
  }
  return out;
}

std::vector<int> HopDistances(const RegionGraph& graph, const std::vector<int>& sources) {
  std::vector<int> dist(graph.size(), -1);
  std::deque<int> queue;
  for (int s : sources) {
    if (dist.at(s) < 0) {
      dist[s] = 0;
      queue.push_back(s);
    }
  }
  while (!queue.empty()) {
    const int r = queue.front();
    queue.pop_front();
    for (int n : graph.neighbors[r]) {
      if (dist[n] < 0) {
        dist[n] = dist[r] + 1;
        queue.push_back(n);
      }
    }
  }
  return dist;
}

std::vector<int> ConnectedComponents(const RegionGraph& graph) {
  std::vector<int> label(graph.size(), -1);
  int next = 0;
  for (int r = 0; r < graph.size(); ++r) {
    if (label[r] >= 0) continue;
    const std::vector<int> d = HopDistances(graph, {r});
    for (int k = 0; k < graph.size(); ++k) {
      if (d[k] >= 0) label[k] = next;
    }
    ++next;
  }
  return label;
}

std::vector<std::vector<int>> PruneCandidates(const RegionGraph& graph,
                                              std::vector<std::vector<int>> candidates) {
  const int n = static_cast<int>(candidates.size());
  const int R = graph.size();
  for (auto& c : candidates) {
    std::sort(c.begin(), c.end());
    c.erase(std::unique(c.begin(), c.end()), c.end());
  }
  // Forward: a region survives if it is reachable from a surviving region of the previous piece.
  std::vector<char> mark(R);
  for (int j = 1; j < n; ++j) {
    std::fill(mark.begin(), mark.end(), 0);
    for (int r : candidates[j - 1]) {
      mark[r] = 1;
      for (int m : graph.neighbors[r]) mark[m] = 1;
    }
    std::vector<int> keep;
    for (int r : candidates[j])
      if (mark[r]) keep.push_back(r);
    candidates[j] = std::move(keep);
  }
  for (int j = n - 2; j >= 0; --j) {
    std::fill(mark.begin(), mark.end(), 0);
    for (int r : candidates[j + 1]) {
      mark[r] = 1;
      for (int m : graph.neighbors[r]) mark[m] = 1;
    }
    std::vector<int> keep;
    for (int r : candidates[j])
      if (mark[r]) keep.push_back(r);
    candidates[j] = std::move(keep);
  }
  bool any_empty = false;
  for (const auto& c : candidates) any_empty = any_empty || c.empty();
  if (any_empty) {
    for (auto& c : candidates) c.clear();
  }
  return candidates;
}

std::string ToString(Disconnection d) {
  switch (d) {
    case Disconnection::kNone:
      return "none";
    case Disconnection::kStartOutsideRegions:
      return "start outside every region";
    case Disconnection::kGoalOutsideRegions:
      return "goal outside every region";
    case Disconnection::kWaypointOutsideRegions:
      return "waypoint outside every region";
    case Disconnection::kDisconnected:
      return "disconnected";
    case Disconnection::kTooFewPieces:
      return "too few pieces";
  }
  return "unknown";
}

namespace {
std::string PointName(int k, int num_points) {
  if (k == 0) return "the start";
  if (k == num_points - 1) return "the goal";
  return "waypoint " + std::to_string(k - 1);
}
}  // namespace

PieceLayout LayOutPieces(const std::vector<geometry::HPolytope>& regions, const RegionGraph& graph,
                         const Eigen::Vector3d& start, const std::vector<Eigen::Vector3d>& waypoints,
                         const Eigen::Vector3d& goal, double margin, int num_pieces,
                         int extra_pieces_per_leg) {
  if (extra_pieces_per_leg < 0) {
    throw std::invalid_argument("LayOutPieces: extra_pieces_per_leg is " +
                                std::to_string(extra_pieces_per_leg) + "; expected >= 0");
  }
  if (num_pieces < 0) {
    throw std::invalid_argument("LayOutPieces: num_pieces is " + std::to_string(num_pieces) +
                                "; expected >= 0 (0 chooses automatically)");
  }
  PieceLayout out;
  std::vector<Eigen::Vector3d> points;
  points.push_back(start);
  for (const auto& w : waypoints) points.push_back(w);
  points.push_back(goal);
  const int np = static_cast<int>(points.size());
  for (int k = 0; k < np; ++k) {
    out.point_regions.push_back(RegionsContainingPoint(regions, points[k], margin));
    if (out.point_regions.back().empty()) {
      if (k == 0) {
        out.disconnection = Disconnection::kStartOutsideRegions;
      } else if (k == np - 1) {
        out.disconnection = Disconnection::kGoalOutsideRegions;
      } else {
        out.disconnection = Disconnection::kWaypointOutsideRegions;
        out.index = k - 1;
      }
      out.message = PointName(k, np) + " is not inside any region (with margin " +
                    std::to_string(margin) + " m)";
      return out;
    }
  }
  const std::vector<int> component = ConnectedComponents(graph);
  for (int leg = 0; leg + 1 < np; ++leg) {
    const std::vector<int> d = HopDistances(graph, out.point_regions[leg]);
    int best = -1;
    for (int r : out.point_regions[leg + 1]) {
      if (d[r] >= 0 && (best < 0 || d[r] < best)) best = d[r];
    }
    if (best < 0) {
      out.disconnection = Disconnection::kDisconnected;
      out.index = leg;
      out.message = PointName(leg + 1, np) + " (region component " +
                    std::to_string(component[out.point_regions[leg + 1][0]]) +
                    ") is not reachable from " + PointName(leg, np) + " (component " +
                    std::to_string(component[out.point_regions[leg][0]]) +
                    ") through overlapping regions";
      return out;
    }
    out.leg_min_pieces.push_back(best + 1);
  }
  const int legs = np - 1;
  int min_total = 0;
  for (int m : out.leg_min_pieces) min_total += m;
  out.leg_pieces = out.leg_min_pieces;
  if (num_pieces == 0) {
    for (int& p : out.leg_pieces) p += extra_pieces_per_leg;
  } else {
    if (num_pieces < min_total) {
      out.disconnection = Disconnection::kTooFewPieces;
      out.message = "the mission needs at least " + std::to_string(min_total) +
                    " pieces through the region graph; " + std::to_string(num_pieces) +
                    " were requested";
      return out;
    }
    // Largest-remainder split of the extra pieces in proportion to the legs' minimum counts.
    const int extra = num_pieces - min_total;
    std::vector<std::pair<double, int>> remainder;
    int given = 0;
    for (int l = 0; l < legs; ++l) {
      const double share = static_cast<double>(extra) * out.leg_min_pieces[l] / min_total;
      const int whole = static_cast<int>(share);
      out.leg_pieces[l] += whole;
      given += whole;
      remainder.emplace_back(-(share - whole), l);
    }
    std::sort(remainder.begin(), remainder.end());
    for (int k = 0; k < extra - given; ++k) ++out.leg_pieces[remainder[k].second];
  }
  int total = 0;
  for (int l = 0; l < legs; ++l) {
    total += out.leg_pieces[l];
    if (l + 1 < legs) out.waypoint_breakpoints.push_back(total);
  }
  out.num_pieces = total;
  std::vector<int> all(graph.size());
  for (int r = 0; r < graph.size(); ++r) all[r] = r;
  std::vector<std::vector<int>> cand(total, all);
  auto restrict = [&](int piece, const std::vector<int>& allowed) {
    std::vector<int> keep;
    std::set_intersection(cand[piece].begin(), cand[piece].end(), allowed.begin(), allowed.end(),
                          std::back_inserter(keep));
    cand[piece] = std::move(keep);
  };
  restrict(0, out.point_regions[0]);
  for (size_t w = 0; w < out.waypoint_breakpoints.size(); ++w) {
    const int k = out.waypoint_breakpoints[w];
    restrict(k - 1, out.point_regions[w + 1]);
    restrict(k, out.point_regions[w + 1]);
  }
  restrict(total - 1, out.point_regions[np - 1]);
  out.candidates = PruneCandidates(graph, std::move(cand));
  if (out.candidates.empty() || out.candidates[0].empty()) {
    out.disconnection = Disconnection::kTooFewPieces;
    out.message = "no chain of overlapping regions fits " + std::to_string(total) +
                  " pieces with the waypoints at breakpoints";
  }
  return out;
}

}  // namespace clutterfly::planning
