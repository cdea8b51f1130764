#include "clutterfly/optimization/branch_and_bound.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <queue>
#include <exception>
#include <stdexcept>
#include <thread>

namespace clutterfly::optimization {

std::string ToString(BranchAndBoundResult::Status status) {
  using S = BranchAndBoundResult::Status;
  switch (status) {
    case S::kOptimal:
      return "optimal";
    case S::kFeasible:
      return "feasible";
    case S::kInfeasible:
      return "infeasible";
    case S::kTimeLimit:
      return "time limit";
    case S::kNodeLimit:
      return "node limit";
    case S::kNumericalError:
      return "numerical error";
  }
  return "unknown";
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Node {
  long id{0};
  int depth{0};
  BinaryFixings fixings;
  std::shared_ptr<const Relaxation> relaxation;
  /** The node's own relaxation failed: `relaxation` is its parent's, a stand-in. */
  bool stand_in{false};
};

struct NodeOrder {
  /** Priority queue is a max-heap: "a after b" when a has the larger bound, or the same bound
  and a later id. */
  bool operator()(const Node& a, const Node& b) const {
    if (a.relaxation->bound != b.relaxation->bound) {
      return a.relaxation->bound > b.relaxation->bound;
    }
    return a.id > b.id;
  }
};

void ValidateOptions(const BranchAndBoundProblem& p, const BranchAndBoundOptions& o) {
  if (!p.relax) throw std::invalid_argument("BranchAndBoundProblem.relax is empty");
  if (p.num_binaries < 0) {
    throw std::invalid_argument("BranchAndBoundProblem.num_binaries is " +
                                std::to_string(p.num_binaries) + "; expected >= 0");
  }
  auto nonneg = [](double v, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("BranchAndBoundOptions.") + name + " is " +
                                  std::to_string(v) + "; expected a finite number >= 0");
    }
  };
  nonneg(o.relative_gap, "relative_gap");
  nonneg(o.absolute_gap, "absolute_gap");
  if (!(o.time_limit > 0.0)) {
    throw std::invalid_argument("BranchAndBoundOptions.time_limit is " +
                                std::to_string(o.time_limit) + "; expected a positive number");
  }
  if (o.max_nodes < 1) {
    throw std::invalid_argument("BranchAndBoundOptions.max_nodes is " +
                                std::to_string(o.max_nodes) + "; expected >= 1");
  }
  if (!(o.integrality_tolerance >= 0.0 && o.integrality_tolerance < 0.5)) {
    throw std::invalid_argument("BranchAndBoundOptions.integrality_tolerance is " +
                                std::to_string(o.integrality_tolerance) +
                                "; expected a number in [0, 0.5)");
  }
  if (o.num_threads < 1) {
    throw std::invalid_argument("BranchAndBoundOptions.num_threads is " +
                                std::to_string(o.num_threads) + "; expected >= 1");
  }
  if (p.objective_lower_bound && !(*p.objective_lower_bound < kInf)) {
    throw std::invalid_argument("BranchAndBoundProblem.objective_lower_bound is " +
                                std::to_string(*p.objective_lower_bound) +
                                "; expected a number below +infinity");
  }
  if (o.heuristic_period < 0) {
    throw std::invalid_argument("BranchAndBoundOptions.heuristic_period is " +
                                std::to_string(o.heuristic_period) + "; expected >= 0");
  }
}

}  // namespace

BranchAndBoundResult SolveBranchAndBound(const BranchAndBoundProblem& problem,
                                         const BranchAndBoundOptions& options) {
  ValidateOptions(problem, options);
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const int nb = problem.num_binaries;

  BranchAndBoundResult result;
  std::priority_queue<Node, std::vector<Node>, NodeOrder> open;
  long next_id = 0;
  // Bounds of subtrees whose relaxation failed: they stay in the global lower bound.
  double failed_bound = kInf;
  // Smallest bound of a node pruned against an incumbent (BranchAndBoundResult::pruned_bound).
  double pruned_bound = kInf;
  bool stopped_by_time = false, stopped_by_nodes = false;

  auto incumbent_value = [&] { return result.incumbent ? result.incumbent->objective : kInf; };
  auto prune_threshold = [&] {
    const double inc = incumbent_value();
    if (!std::isfinite(inc)) return kInf;
    return inc - std::max(options.absolute_gap, options.relative_gap * std::abs(inc));
  };
  // The node of a depth-first dive (options.dive_until_incumbent), held apart from `open`.
  std::optional<Node> dive;
  auto lower_bound = [&] {
    double lb = failed_bound;
    if (!open.empty()) lb = std::min(lb, open.top().relaxation->bound);
    if (dive) lb = std::min(lb, dive->relaxation->bound);
    return std::min(lb, incumbent_value());
  };
  auto gap_of = [&](double inc, double lb) {
    if (!std::isfinite(inc)) return kInf;
    return std::max(0.0, inc - lb) / std::max(std::abs(inc), 1e-12);
  };
  auto report = [&] {
    if (!options.progress) return;
    BranchAndBoundProgress p;
    p.nodes_explored = result.nodes_explored;
    p.open_nodes = static_cast<int>(open.size()) + (dive ? 1 : 0);
    p.incumbent = incumbent_value();
    p.lower_bound = lower_bound();
    p.gap = gap_of(p.incumbent, p.lower_bound);
    p.elapsed_seconds = elapsed();
    options.progress(p);
  };
  auto offer = [&](Incumbent candidate) {
    if (static_cast<int>(candidate.binaries.size()) != nb) {
      throw std::invalid_argument("SolveBranchAndBound: an incumbent has " +
                                  std::to_string(candidate.binaries.size()) +
                                  " binaries; expected " + std::to_string(nb));
    }
    if (candidate.objective < incumbent_value()) result.incumbent = std::move(candidate);
  };
  auto is_integral = [&](const Eigen::VectorXd& v) {
    for (int i = 0; i < nb; ++i) {
      if (std::min(std::abs(v[i]), std::abs(1.0 - v[i])) > options.integrality_tolerance) {
        return false;
      }
    }
    return true;
  };

  // Whether a node may still be solved; if not, its parent's bound stays in the global bound.
  auto admit = [&](const Relaxation* parent, int planned) {
    if (elapsed() >= options.time_limit) {
      stopped_by_time = true;
      failed_bound = std::min(failed_bound, parent ? parent->bound : -kInf);
      return false;
    }
    if (result.nodes_explored + planned >= options.max_nodes) {
      stopped_by_nodes = true;
      failed_bound = std::min(failed_bound, parent ? parent->bound : -kInf);
      return false;
    }
    return true;
  };
  // Files a solved relaxation: pruned, incumbent, failed or open; returns the node if it stays
  // open.
  auto file = [&](BinaryFixings fixings, int depth, const Relaxation* parent,
                  std::shared_ptr<Relaxation> relaxation) -> std::optional<Node> {
    ++result.nodes_explored;
    if (relaxation->status == Relaxation::Status::kInfeasible) return std::nullopt;
    if (relaxation->status == Relaxation::Status::kStopped) {
      stopped_by_time = true;
      failed_bound = std::min(failed_bound, parent ? parent->bound : -kInf);
      return std::nullopt;
    }
    if (relaxation->status == Relaxation::Status::kFailed) {
      ++result.failed_nodes;
      bool any_free = false;
      for (signed char f : fixings) any_free = any_free || f < 0;
      if ((parent != nullptr || problem.objective_lower_bound) && any_free) {
        // Keep the subtree: the parent's relaxation (at the root, the problem's bound) is a
        // valid, looser bound for it, and its children are smaller problems that usually solve.
        std::shared_ptr<Relaxation> stand_in;
        if (parent != nullptr) {
          stand_in = std::make_shared<Relaxation>(*parent);
        } else {
          stand_in = std::make_shared<Relaxation>();
          stand_in->bound = *problem.objective_lower_bound;
          stand_in->binaries = Eigen::VectorXd::Constant(nb, 0.5);
        }
        stand_in->status = Relaxation::Status::kSolved;
        return Node{next_id++, depth, std::move(fixings), std::move(stand_in), true};
      }
      ++result.dropped_nodes;
      failed_bound = std::min(failed_bound, parent ? parent->bound : -kInf);
      return std::nullopt;
    }
    // A child's bound is at least its parent's (the parent's relaxation is looser).
    if (parent) relaxation->bound = std::max(relaxation->bound, parent->bound);
    if (relaxation->bound >= prune_threshold()) {
      pruned_bound = std::min(pruned_bound, relaxation->bound);
      return std::nullopt;
    }
    if (relaxation->binaries.size() != nb) {
      throw std::invalid_argument("SolveBranchAndBound: a relaxation returned " +
                                  std::to_string(relaxation->binaries.size()) +
                                  " binaries; expected " + std::to_string(nb));
    }
    using F = Relaxation::Feasibility;
    const bool feasible = relaxation->feasibility == F::kByBinaries
                              ? is_integral(relaxation->binaries)
                              : relaxation->feasibility == F::kFeasible;
    if (feasible) {
      Incumbent inc;
      inc.objective = relaxation->bound;
      if (relaxation->feasibility == F::kFeasible) {
        if (!std::isfinite(relaxation->objective)) {
          throw std::invalid_argument(
              "SolveBranchAndBound: a relaxation reported a feasible solution with objective " +
              std::to_string(relaxation->objective) + "; expected a finite number");
        }
        inc.objective = relaxation->objective;
      }
      inc.binaries.resize(nb);
      for (int i = 0; i < nb; ++i) inc.binaries[i] = relaxation->binaries[i] > 0.5 ? 1 : 0;
      inc.payload = relaxation->payload;
      offer(std::move(inc));
      return std::nullopt;
    }
    return Node{next_id++, depth, std::move(fixings), std::move(relaxation), false};
  };

  if (admit(nullptr, 0)) {
    BinaryFixings root(nb, -1);
    const RelaxationContext context{prune_threshold(), 0, incumbent_value()};
    auto relaxation = std::make_shared<Relaxation>(problem.relax(root, nullptr, context));
    if (std::optional<Node> n = file(std::move(root), 0, nullptr, std::move(relaxation))) {
      open.push(std::move(*n));
    }
  }
  report();
  int branched = 0;
  while (!open.empty() || dive) {
    if (dive && result.incumbent) {
      // The dive found an incumbent: best first from now on.
      open.push(std::move(*dive));
      dive.reset();
    }
    if (!dive && open.top().relaxation->bound >= prune_threshold()) {
      // Best-first: every open node is at least this bound, so all can be pruned.
      pruned_bound = std::min(pruned_bound, open.top().relaxation->bound);
      while (!open.empty()) open.pop();
      break;
    }
    if (stopped_by_time || stopped_by_nodes) break;
    Node node;
    if (dive) {
      node = std::move(*dive);
      dive.reset();
    } else {
      node = open.top();
      open.pop();
    }
    const Relaxation& rel = *node.relaxation;
    if (problem.heuristic && !node.stand_in &&
        (branched == 0 ||
         (options.heuristic_period > 0 && branched % options.heuristic_period == 0))) {
      if (std::optional<Incumbent> h = problem.heuristic(node.fixings, rel)) offer(std::move(*h));
    }
    ++branched;
    if (rel.bound >= prune_threshold()) {
      pruned_bound = std::min(pruned_bound, rel.bound);
      report();
      continue;
    }
    std::vector<BinaryFixings> children;
    if (problem.branch && !node.stand_in) {
      children = problem.branch(node.fixings, rel);
    } else {
      // Most fractional free binary (of the stand-in's relaxation for a failed node: the
      // caller's rule may choose a binary this node already fixes).
      int best = -1;
      double best_frac = -1.0;
      for (int i = 0; i < nb; ++i) {
        if (node.fixings[i] >= 0) continue;
        const double frac = std::min(rel.binaries[i], 1.0 - rel.binaries[i]);
        if (frac > best_frac) {
          best_frac = frac;
          best = i;
        }
      }
      if (best >= 0) {
        BinaryFixings one = node.fixings, zero = node.fixings;
        one[best] = 1;
        zero[best] = 0;
        children = {one, zero};
      }
    }
    for (const BinaryFixings& child : children) {
      if (static_cast<int>(child.size()) != nb) {
        throw std::invalid_argument("SolveBranchAndBound: a branching rule returned a child with " +
                                    std::to_string(child.size()) + " fixings; expected " +
                                    std::to_string(nb));
      }
      int extra = 0;
      for (int i = 0; i < nb; ++i) {
        if (node.fixings[i] >= 0 && child[i] != node.fixings[i]) {
          throw std::invalid_argument(
              "SolveBranchAndBound: a branching rule returned a child that changes fixed "
              "binary " + std::to_string(i));
        }
        if (node.fixings[i] < 0 && child[i] >= 0) ++extra;
      }
      if (extra == 0) {
        throw std::invalid_argument(
            "SolveBranchAndBound: a branching rule returned a child that fixes no new binary");
      }
    }
    // Solve the admitted children (at most num_threads at a time), then file them in order.
    std::vector<size_t> admitted;
    for (size_t c = 0; c < children.size(); ++c) {
      if (admit(&rel, static_cast<int>(admitted.size()))) admitted.push_back(c);
    }
    std::vector<std::shared_ptr<Relaxation>> solved(children.size());
    // The incumbent changes only when the children are filed, so all see the same cutoff.
    const RelaxationContext context{prune_threshold(), node.depth + 1, incumbent_value()};
    for (size_t first = 0; first < admitted.size(); first += options.num_threads) {
      const size_t last = std::min(admitted.size(), first + options.num_threads);
      std::vector<std::thread> workers;
      std::vector<std::exception_ptr> errors(last - first);
      for (size_t k = first + 1; k < last; ++k) {
        workers.emplace_back([&, k] {
          try {
            solved[admitted[k]] = std::make_shared<Relaxation>(problem.relax(children[admitted[k]], &rel, context));
          } catch (...) {
            errors[k - first] = std::current_exception();
          }
        });
      }
      try {
        solved[admitted[first]] = std::make_shared<Relaxation>(problem.relax(children[admitted[first]], &rel, context));
      } catch (...) {
        errors[0] = std::current_exception();
      }
      for (std::thread& w : workers) w.join();
      for (const std::exception_ptr& e : errors) {
        if (e) std::rethrow_exception(e);
      }
    }
    for (size_t c : admitted) {
      std::optional<Node> child = file(children[c], node.depth + 1, &rel, std::move(solved[c]));
      if (!child) continue;
      if (options.dive_until_incumbent && !result.incumbent && !dive) {
        dive = std::move(*child);
      } else {
        open.push(std::move(*child));
      }
    }
    report();
  }

  result.seconds = elapsed();
  result.lower_bound = lower_bound();
  result.pruned_bound = pruned_bound;
  const double inc = incumbent_value();
  result.gap = gap_of(inc, result.lower_bound);
  using S = BranchAndBoundResult::Status;
  if (result.incumbent) {
    const bool closed =
        inc - result.lower_bound <= std::max(options.absolute_gap, options.relative_gap * std::abs(inc));
    // A dropped failed leaf leaves part of the tree unproven: at best feasible, as documented.
    result.status = closed && result.dropped_nodes == 0 ? S::kOptimal : S::kFeasible;
  } else if (stopped_by_time) {
    result.status = S::kTimeLimit;
  } else if (stopped_by_nodes) {
    result.status = S::kNodeLimit;
  } else if (result.dropped_nodes > 0) {
    result.status = S::kNumericalError;
  } else {
    result.status = S::kInfeasible;
  }
  report();
  return result;
}

}  // namespace clutterfly::optimization
