#include "clutterfly/sysid/data_quality.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>
#include <stdexcept>

namespace clutterfly::sysid {
namespace {

std::string Num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  return v[mid];
}

struct Gaps {
  std::vector<TimeInterval> intervals;
  double median{0.0};
};

// Intervals between consecutive times longer than factor * median (and at most
// upper * median).
Gaps FindGaps(const std::vector<double>& times, double factor, double upper = INFINITY) {
  Gaps g;
  if (times.size() < 2) return g;
  std::vector<double> d;
  d.reserve(times.size() - 1);
  for (size_t i = 1; i < times.size(); ++i) d.push_back(times[i] - times[i - 1]);
  g.median = Median(d);
  for (size_t i = 1; i < times.size(); ++i) {
    const double d_i = times[i] - times[i - 1];
    if (d_i > factor * g.median && d_i <= upper * g.median) {
      g.intervals.push_back({times[i - 1], times[i]});
    }
  }
  return g;
}

DataIssue GapIssue(const std::string& source, const std::string& channel, IssueKind kind,
                   const Gaps& g, const std::string& consequence) {
  DataIssue issue;
  issue.kind = kind;
  issue.source = source;
  issue.channel = channel;
  double longest = 0.0, total = 0.0;
  TimeInterval where;
  for (const TimeInterval& t : g.intervals) {
    total += t.end - t.begin;
    if (t.end - t.begin > longest) {
      longest = t.end - t.begin;
      where = t;
    }
  }
  issue.t_begin = g.intervals.front().begin;
  issue.t_end = g.intervals.back().end;
  issue.message = std::to_string(g.intervals.size()) + " gap(s) in the " + channel +
                  " samples (median interval " + Num(g.median) + " s; longest " + Num(longest) +
                  " s from t = " + Num(where.begin) + " s; " + Num(total) + " s in all): " +
                  consequence;
  return issue;
}

}  // namespace

const char* IssueKindName(IssueKind kind) {
  switch (kind) {
    case IssueKind::kTimeGap: return "time_gap";
    case IssueKind::kDropout: return "dropout";
    case IssueKind::kStuckSensor: return "stuck_sensor";
    case IssueKind::kMissingChannel: return "missing_channel";
    case IssueKind::kNonMonotonicTime: return "non_monotonic_time";
    case IssueKind::kTooLittleData: return "too_little_data";
    case IssueKind::kPoorlyDetermined: return "poorly_determined";
    case IssueKind::kNotIdentifiable: return "not_identifiable";
    case IssueKind::kImplausibleFit: return "implausible_fit";
  }
  return "?";
}

bool DataQualityReport::rejected() const {
  return std::any_of(issues.begin(), issues.end(), [](const DataIssue& i) {
    return i.severity == IssueSeverity::kError;
  });
}

DataQualityReport CheckFlightData(const FlightData& data, const DataQualityOptions& options) {
  if (!(options.lost_sample_factor > 1.0) || !std::isfinite(options.lost_sample_factor)) {
    throw std::invalid_argument("DataQualityOptions.lost_sample_factor = " +
                                Num(options.lost_sample_factor) + ": expected a finite value > 1");
  }
  if (!(options.gap_factor > options.lost_sample_factor) || std::isnan(options.gap_factor)) {
    throw std::invalid_argument("DataQualityOptions.gap_factor = " + Num(options.gap_factor) +
                                ": expected a value > lost_sample_factor = " +
                                Num(options.lost_sample_factor));
  }
  if (options.stuck_run_length < 2) {
    throw std::invalid_argument("DataQualityOptions.stuck_run_length = " +
                                std::to_string(options.stuck_run_length) + ": expected >= 2");
  }
  if (!(options.max_stuck_fraction >= 0.0 && options.max_stuck_fraction <= 1.0)) {
    throw std::invalid_argument("DataQualityOptions.max_stuck_fraction = " +
                                Num(options.max_stuck_fraction) + ": expected a value in [0, 1]");
  }
  DataQualityReport report;
  const std::vector<FlightSample>& s = data.samples;
  const size_t n = s.size();
  report.pose_usable.assign(n, false);
  report.gyro_usable.assign(n, false);
  auto error = [&](IssueKind kind, const std::string& channel, const std::string& message) {
    DataIssue issue;
    issue.kind = kind;
    issue.severity = IssueSeverity::kError;
    issue.source = data.source;
    issue.channel = channel;
    issue.message = message;
    report.issues.push_back(issue);
  };

  for (size_t i = 1; i < n; ++i) {
    if (!(s[i].t >= s[i - 1].t)) {
      error(IssueKind::kNonMonotonicTime, "t",
            "sample " + std::to_string(i) + " at t = " + Num(s[i].t) +
                " s comes before the previous sample's t = " + Num(s[i - 1].t) +
                " s: expected non-decreasing times");
      return report;
    }
  }
  std::vector<double> tc, tp, tg;
  for (const FlightSample& x : s) {
    if (x.command) tc.push_back(x.t);
    if (x.pose) tp.push_back(x.t);
    if (x.gyro) tg.push_back(x.t);
  }
  if (tc.empty()) error(IssueKind::kMissingChannel, "command", "the log has no motor commands");
  if (tp.empty()) error(IssueKind::kMissingChannel, "pose", "the log has no motion-capture poses");
  if (tg.empty()) error(IssueKind::kMissingChannel, "gyro", "the log has no gyro readings");
  if (report.rejected()) return report;

  for (size_t i = 0; i < n; ++i) {
    report.pose_usable[i] = s[i].pose.has_value();
    report.gyro_usable[i] = s[i].gyro.has_value();
  }

  // Missing samples.
  const Gaps command_gaps = FindGaps(tc, options.gap_factor);
  report.command_period = command_gaps.median;
  report.command_gaps = command_gaps.intervals;
  if (!command_gaps.intervals.empty()) {
    report.issues.push_back(GapIssue(data.source, "command", IssueKind::kTimeGap, command_gaps,
                                     "no prediction segment crosses a gap"));
  }
  const Gaps lost =
      FindGaps(tc, options.lost_sample_factor, options.gap_factor);
  if (!lost.intervals.empty()) {
    report.issues.push_back(GapIssue(data.source, "command", IssueKind::kDropout, lost,
                                     "bridged by holding the previous command"));
  }
  if (options.report_measurement_dropouts) {
    const Gaps pose_gaps = FindGaps(tp, options.lost_sample_factor);
    if (!pose_gaps.intervals.empty()) {
      report.issues.push_back(GapIssue(data.source, "pose", IssueKind::kDropout, pose_gaps,
                                       "segments there have fewer pose measurements"));
    }
    const Gaps gyro_gaps = FindGaps(tg, options.lost_sample_factor);
    if (!gyro_gaps.intervals.empty()) {
      report.issues.push_back(GapIssue(data.source, "gyro", IssueKind::kDropout, gyro_gaps,
                                       "segments there have fewer gyro measurements"));
    }
  }

  // Stuck sensors: runs of exactly repeated values, per component.
  struct Component {
    std::string name;
    bool is_pose;
    std::function<bool(const FlightSample&, const FlightSample&)> same;
  };
  auto pos = [](int k) {
    return [k](const FlightSample& a, const FlightSample& b) {
      return a.pose->p_W(k) == b.pose->p_W(k);
    };
  };
  auto gyr = [](int k) {
    return [k](const FlightSample& a, const FlightSample& b) { return (*a.gyro)(k) == (*b.gyro)(k); };
  };
  const std::vector<Component> components = {
      {"pose.px", true, pos(0)},
      {"pose.py", true, pos(1)},
      {"pose.pz", true, pos(2)},
      {"pose.quaternion", true,
       [](const FlightSample& a, const FlightSample& b) {
         return a.pose->q_WB.coeffs() == b.pose->q_WB.coeffs();
       }},
      {"gyro.x", false, gyr(0)},
      {"gyro.y", false, gyr(1)},
      {"gyro.z", false, gyr(2)},
  };
  for (const Component& c : components) {
    std::vector<size_t> idx;  // samples carrying this channel
    for (size_t i = 0; i < n; ++i) {
      if (c.is_pose ? s[i].pose.has_value() : s[i].gyro.has_value()) idx.push_back(i);
    }
    size_t stuck = 0, runs = 0, longest = 0;
    double longest_t0 = 0.0, longest_t1 = 0.0, first_t = 0.0, last_t = 0.0;
    for (size_t a = 0; a < idx.size();) {
      size_t b = a + 1;
      while (b < idx.size() && c.same(s[idx[b]], s[idx[a]])) ++b;
      const size_t len = b - a;
      if (len >= static_cast<size_t>(options.stuck_run_length)) {
        if (runs == 0) first_t = s[idx[a]].t;
        last_t = s[idx[b - 1]].t;
        ++runs;
        stuck += len;
        if (len > longest) {
          longest = len;
          longest_t0 = s[idx[a]].t;
          longest_t1 = s[idx[b - 1]].t;
        }
        for (size_t k = a; k < b; ++k) {
          (c.is_pose ? report.pose_usable : report.gyro_usable)[idx[k]] = false;
        }
      }
      a = b;
    }
    if (runs == 0) continue;
    DataIssue issue;
    issue.kind = IssueKind::kStuckSensor;
    issue.source = data.source;
    issue.channel = c.name;
    issue.t_begin = first_t;
    issue.t_end = last_t;
    const double fraction = static_cast<double>(stuck) / static_cast<double>(idx.size());
    issue.message = c.name + " repeats one value exactly in " + std::to_string(runs) +
                    " run(s) of " + std::to_string(options.stuck_run_length) +
                    " or more samples (longest " + std::to_string(longest) + " samples, t = " +
                    Num(longest_t0) + " to " + Num(longest_t1) + " s; " +
                    Num(100.0 * fraction) + " % of the channel)";
    if (fraction > options.max_stuck_fraction) {
      issue.severity = IssueSeverity::kError;
      issue.message += ": more than " + Num(100.0 * options.max_stuck_fraction) +
                       " % stuck, the sensor is not usable";
    } else {
      issue.message += ": those " + std::string(c.is_pose ? "poses" : "gyro readings") +
                       " are left out";
    }
    report.issues.push_back(issue);
  }
  return report;
}

}  // namespace clutterfly::sysid
