#include "clutterfly/planning/chain_spec.h"

namespace clutterfly::planning {

std::string ToString(SolveStatus status) {
  switch (status) {
    case SolveStatus::kOptimal: return "optimal";
    case SolveStatus::kFeasible: return "feasible";
    case SolveStatus::kInfeasible: return "infeasible";
    case SolveStatus::kTimeLimit: return "time limit";
    case SolveStatus::kNumericalError: return "numerical error";
  }
  return "unknown";
}

}  // namespace clutterfly::planning
