#pragma once
// A synthetic but realistic report (a few boxes and poles, two regions, a helix-like plan and a
// noisy "flight") for the report's own tests, independent of the planner and simulator.

#include "clutterfly/report/report.h"

namespace clutterfly::report::testing {

ReportData SampleReport();

}  // namespace clutterfly::report::testing
