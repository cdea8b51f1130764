#pragma once
/** @file
Summaries of timing samples (loop jitter, latencies) for the station's timing report. */

#include <vector>

namespace clutterfly::station {

/** Order statistics of a set of durations, seconds. All zero when count is 0. */
struct TimingStatistics {
  int count{0};
  double mean{0.0};
  double p50{0.0};
  double p95{0.0};
  double p99{0.0};
  double max{0.0};
};

/** Summarizes `samples` (seconds; any order). Percentiles by the nearest-rank rule. */
TimingStatistics Summarize(std::vector<double> samples);

}  // namespace clutterfly::station
