// Plans a course with the installed library, as `clutterfly plan COURSE --csv traj.csv` does:
// the same settings (planning::PlanSettings, the CLI's defaults), the same retiming, the same CSV.
//
//   plan_course [COURSE_OR_FILE [traj.csv]]

#include <cstdio>
#include <exception>
#include <string>

#include "clutterfly/environment/mission.h"
#include "clutterfly/io/crazyswarm_csv.h"
#include "clutterfly/planning/pipeline.h"

int main(int argc, char** argv) {
  namespace cf = clutterfly;
  const std::string spec = argc > 1 ? argv[1] : "strings";
  try {
    const cf::environment::Environment env = cf::environment::LoadValidEnvironment(spec);
    const cf::planning::PlanSettings settings;  // the CLI's defaults: tight, 10 s, 1 m/s, ...
    const cf::planning::PipelineResult r =
        cf::planning::PlanThroughEnvironment(env, cf::planning::PipelineOptionsOf(settings));
    const auto& plan = r.plan;
    if (plan.status != cf::planning::PlanStatus::kOptimal && plan.status != cf::planning::PlanStatus::kFeasible) {
      std::fprintf(stderr, "%s: %s: %s\n", spec.c_str(), cf::planning::ToString(plan.status).c_str(),
                   plan.message.c_str());
      return 3;
    }
    const cf::trajectory::PiecewisePolynomial traj = cf::planning::TimedTrajectory(plan.trajectory, settings);
    std::printf("%s: %s, %d regions, %d pieces, %.3f s, %s\n", env.name.c_str(),
                cf::planning::ToString(plan.status).c_str(), r.regions.size(), traj.num_pieces(),
                traj.total_duration(), plan.certificate.summary.c_str());
    if (argc > 2) cf::io::WriteCrazyswarmCsv(argv[2], traj);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plan_course: error: %s\n", e.what());
    return 2;
  }
}
