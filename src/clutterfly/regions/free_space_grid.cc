#include "clutterfly/regions/free_space_grid.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>

namespace clutterfly::regions {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3i;

// Step cost: length x (1 + kClearanceWeight (1 - c / kClearanceCells)) for a clearance of
// c < kClearanceCells cells. At least the length, so the straight-line heuristic stays exact.
constexpr double kClearanceWeight = 2.0;
constexpr int kClearanceCells = 4;
// The end points link to surely-free cells at most this many cells away (Chebyshev).
constexpr int kLinkCells = 3;
// Rounding allowance of the cell tests (metres): a cell is surely free only if it clears an
// obstacle face by this much, and blocks the optimistic grid only if it is this deep inside.
constexpr double kTestAllowance = 1e-9;

}  // namespace

FreeSpaceGrid::FreeSpaceGrid(const ObstacleSet& obstacles, const Eigen::AlignedBox3d& bounds,
                             int max_cells)
    : bounds_(bounds) {
  const Vector3d extent = bounds.max() - bounds.min();
  if (!bounds.min().allFinite() || !bounds.max().allFinite() || !(extent.minCoeff() > 0.0)) {
    throw std::invalid_argument("FreeSpaceGrid: the bounds must be a finite box of positive size");
  }
  if (max_cells < 8) {
    throw std::invalid_argument("FreeSpaceGrid: max_cells is " + std::to_string(max_cells) +
                                "; expected >= 8");
  }
  // Cells as cubic as the bounds allow: edge h with prod(ceil(extent / h)) <= max_cells.
  double h = std::cbrt(extent.prod() / max_cells);
  for (int it = 0; it < 64; ++it) {
    const Vector3d n = (extent / h).array().ceil();
    if (n.prod() <= max_cells) break;
    h *= 1.02;
  }
  for (int a = 0; a < 3; ++a) {
    dims_[a] = std::max(1, static_cast<int>(std::ceil(extent[a] / h)));
    size_[a] = extent[a] / dims_[a];
  }
  const int total = dims_.prod();
  surely_free_.assign(total, 1);
  possibly_free_.assign(total, 1);
  const Vector3d half = 0.5 * size_;
  // The obstacles whose boxes meet the bounds, through the tree (the flags are and-ed, so the
  // order does not matter).
  obstacles.tree().ForEachIntersecting(bounds, [&](int o) {
    const geometry::HPolytope& poly = obstacles.halfspaces(o);
    const Eigen::AlignedBox3d& box = obstacles.box(o);
    Vector3i lo, hi;
    bool outside = false;
    for (int a = 0; a < 3; ++a) {
      lo[a] = static_cast<int>(std::floor((box.min()[a] - bounds.min()[a]) / size_[a])) - 1;
      hi[a] = static_cast<int>(std::floor((box.max()[a] - bounds.min()[a]) / size_[a])) + 1;
      lo[a] = std::max(lo[a], 0);
      hi[a] = std::min(hi[a], dims_[a] - 1);
      outside = outside || lo[a] > hi[a];
    }
    if (outside) return;
    const Eigen::MatrixXd abs_a = poly.A().cwiseAbs();
    const Eigen::VectorXd reach = abs_a * half;  // max over the corners of a.(corner - centre)
    for (int k = lo.z(); k <= hi.z(); ++k) {
      for (int j = lo.y(); j <= hi.y(); ++j) {
        for (int i = lo.x(); i <= hi.x(); ++i) {
          const int idx = Index(i, j, k);
          if (!surely_free_[idx] && !possibly_free_[idx]) continue;
          const Vector3d c = Center(idx);
          const Eigen::VectorXd ac = poly.A() * c;
          bool separated = false, inside = true;
          for (int l = 0; l < poly.num_faces(); ++l) {
            separated = separated || ac[l] - reach[l] > poly.b()[l] + kTestAllowance;
            inside = inside && ac[l] + reach[l] <= poly.b()[l] - kTestAllowance;
          }
          if (!separated) surely_free_[idx] = 0;
          if (inside) possibly_free_[idx] = 0;
        }
      }
    }
  });
  // Components of the possibly-free cells (26-connectivity).
  component_.assign(total, -1);
  int label = 0;
  std::vector<int> stack;
  for (int start = 0; start < total; ++start) {
    if (!possibly_free_[start] || component_[start] >= 0) continue;
    component_[start] = label;
    stack.push_back(start);
    while (!stack.empty()) {
      const int u = stack.back();
      stack.pop_back();
      const int ui = u % dims_.x(), uj = (u / dims_.x()) % dims_.y(), uk = u / (dims_.x() * dims_.y());
      for (int dk = -1; dk <= 1; ++dk) {
        for (int dj = -1; dj <= 1; ++dj) {
          for (int di = -1; di <= 1; ++di) {
            const int i = ui + di, j = uj + dj, k = uk + dk;
            if (i < 0 || j < 0 || k < 0 || i >= dims_.x() || j >= dims_.y() || k >= dims_.z()) continue;
            const int v = Index(i, j, k);
            if (!possibly_free_[v] || component_[v] >= 0) continue;
            component_[v] = label;
            stack.push_back(v);
          }
        }
      }
    }
    ++label;
  }
  // Clearance of the surely-free cells, in cells, capped at kClearanceCells.
  clearance_.assign(total, kClearanceCells);
  std::deque<int> queue;
  for (int u = 0; u < total; ++u) {
    if (!surely_free_[u]) {
      clearance_[u] = 0;
      queue.push_back(u);
    }
  }
  while (!queue.empty()) {
    const int u = queue.front();
    queue.pop_front();
    if (clearance_[u] + 1 >= kClearanceCells) continue;
    const int ui = u % dims_.x(), uj = (u / dims_.x()) % dims_.y(), uk = u / (dims_.x() * dims_.y());
    const int nb[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (const auto& d : nb) {
      const int i = ui + d[0], j = uj + d[1], k = uk + d[2];
      if (i < 0 || j < 0 || k < 0 || i >= dims_.x() || j >= dims_.y() || k >= dims_.z()) continue;
      const int v = Index(i, j, k);
      if (clearance_[v] <= clearance_[u] + 1) continue;
      clearance_[v] = clearance_[u] + 1;
      queue.push_back(v);
    }
  }
}

int FreeSpaceGrid::num_surely_free() const {
  return static_cast<int>(std::count(surely_free_.begin(), surely_free_.end(), 1));
}

int FreeSpaceGrid::num_possibly_free() const {
  return static_cast<int>(std::count(possibly_free_.begin(), possibly_free_.end(), 1));
}

Vector3i FreeSpaceGrid::CellOf(const Vector3d& x) const {
  Vector3i c;
  for (int a = 0; a < 3; ++a) {
    c[a] = std::clamp(static_cast<int>(std::floor((x[a] - bounds_.min()[a]) / size_[a])), 0,
                      dims_[a] - 1);
  }
  return c;
}

Vector3d FreeSpaceGrid::Center(int index) const {
  const int i = index % dims_.x(), j = (index / dims_.x()) % dims_.y(),
            k = index / (dims_.x() * dims_.y());
  return bounds_.min() + Vector3d((i + 0.5) * size_.x(), (j + 0.5) * size_.y(), (k + 0.5) * size_.z());
}

bool FreeSpaceGrid::ProvablyDisconnected(const Vector3d& p, const Vector3d& q) const {
  if (!bounds_.contains(p) || !bounds_.contains(q)) return true;
  const Vector3i cp = CellOf(p), cq = CellOf(q);
  const int a = component_[Index(cp.x(), cp.y(), cp.z())];
  const int b = component_[Index(cq.x(), cq.y(), cq.z())];
  return a < 0 || b < 0 || a != b;
}

std::vector<Vector3d> FreeSpaceGrid::Path(
    const Vector3d& p, const Vector3d& q,
    const std::function<bool(const Vector3d&, const Vector3d&)>& segment_free) const {
  // The surely-free cells near x that a free segment from x reaches, nearest first.
  auto links = [&](const Vector3d& x) {
    std::vector<std::pair<double, int>> c;
    const Vector3i cx = CellOf(x);
    for (int dk = -kLinkCells; dk <= kLinkCells; ++dk) {
      for (int dj = -kLinkCells; dj <= kLinkCells; ++dj) {
        for (int di = -kLinkCells; di <= kLinkCells; ++di) {
          const int i = cx.x() + di, j = cx.y() + dj, k = cx.z() + dk;
          if (i < 0 || j < 0 || k < 0 || i >= dims_.x() || j >= dims_.y() || k >= dims_.z()) continue;
          const int v = Index(i, j, k);
          if (surely_free_[v]) c.push_back({(Center(v) - x).norm(), v});
        }
      }
    }
    std::sort(c.begin(), c.end());
    std::vector<int> out;
    for (const auto& [d, v] : c) {
      if (out.size() >= 4) break;
      if (segment_free(x, Center(v))) out.push_back(v);
    }
    return out;
  };
  const std::vector<int> from_p = links(p), to_q = links(q);
  if (from_p.empty() || to_q.empty()) return {};
  const int total = dims_.prod();
  std::vector<char> goal(total, 0);
  for (int v : to_q) goal[v] = 1;
  std::vector<double> best(total, std::numeric_limits<double>::infinity());
  std::vector<int> parent(total, -1);
  std::vector<char> closed(total, 0);
  using Item = std::pair<double, int>;  // (f, cell); ties by cell index
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  for (int v : from_p) {
    const double g = (Center(v) - p).norm();
    if (g < best[v]) {
      best[v] = g;
      open.push({g + (Center(v) - q).norm(), v});
    }
  }
  int reached = -1;
  while (!open.empty()) {
    const int u = open.top().second;
    open.pop();
    if (closed[u]) continue;
    closed[u] = 1;
    if (goal[u]) {
      reached = u;
      break;
    }
    const Vector3d cu = Center(u);
    const int ui = u % dims_.x(), uj = (u / dims_.x()) % dims_.y(), uk = u / (dims_.x() * dims_.y());
    for (int dk = -1; dk <= 1; ++dk) {
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          if (di == 0 && dj == 0 && dk == 0) continue;
          const int i = ui + di, j = uj + dj, k = uk + dk;
          if (i < 0 || j < 0 || k < 0 || i >= dims_.x() || j >= dims_.y() || k >= dims_.z()) continue;
          const int v = Index(i, j, k);
          if (!surely_free_[v] || closed[v]) continue;
          const Vector3d cv = Center(v);
          const int c = std::min(clearance_[u], clearance_[v]);
          const double penalty =
              1.0 + kClearanceWeight * (1.0 - static_cast<double>(c) / kClearanceCells);
          const double g = best[u] + (cv - cu).norm() * penalty;
          if (g >= best[v]) continue;
          best[v] = g;
          parent[v] = u;
          open.push({g + (cv - q).norm(), v});
        }
      }
    }
  }
  if (reached < 0) return {};
  std::vector<Vector3d> out{q};
  for (int v = reached; v >= 0; v = parent[v]) out.push_back(Center(v));
  out.push_back(p);
  std::reverse(out.begin(), out.end());
  return out;
}

}  // namespace clutterfly::regions
