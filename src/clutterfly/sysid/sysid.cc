#include "clutterfly/sysid/sysid.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include "clutterfly/model/motor.h"
#include "clutterfly/model/rotation.h"
#include "clutterfly/sysid/prediction.h"

namespace clutterfly::sysid {

PlantCoefficients<double> CoefficientsOf(const model::VehicleParameters& p) {
  PlantCoefficients<double> c;
  c.kf = p.rotor.kf;
  c.km = p.rotor.km;
  c.ixx = p.inertia(0, 0);
  c.iyy = p.inertia(1, 1);
  c.izz = p.inertia(2, 2);
  c.tau = p.rotor.time_constant;
  c.mass = p.mass;
  c.instant_motors = !(p.rotor.time_constant > 0.0);
  return c;
}

const char* SysidStatusName(SysidStatus status) {
  switch (status) {
    case SysidStatus::kConverged: return "converged";
    case SysidStatus::kFlagged: return "flagged";
    case SysidStatus::kNotConverged: return "not_converged";
    case SysidStatus::kRejected: return "rejected";
  }
  return "?";
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

[[noreturn]] void BadOption(const std::string& name, double value, const std::string& expected) {
  throw std::invalid_argument("SysidOptions." + name + " = " + Num(value) + ": expected " +
                              expected);
}

void ValidateOptions(const SysidOptions& o, const model::VehicleParameters& start) {
  auto positive = [](const std::string& name, double v) {
    if (!(std::isfinite(v) && v > 0.0)) BadOption(name, v, "a finite value > 0");
  };
  positive("segment_duration", o.segment_duration);
  if (!(std::isfinite(o.motor_warmup) && o.motor_warmup >= 0.0)) {
    BadOption("motor_warmup", o.motor_warmup, "a finite value >= 0");
  }
  positive("max_step", o.max_step);
  if (o.min_poses_per_segment < 2) {
    BadOption("min_poses_per_segment", o.min_poses_per_segment, "an integer >= 2");
  }
  positive("position_sigma", o.position_sigma);
  positive("attitude_sigma", o.attitude_sigma);
  positive("gyro_sigma", o.gyro_sigma);
  if (o.reweighting_passes < 0) BadOption("reweighting_passes", o.reweighting_passes, ">= 0");
  positive("max_relative_standard_error", o.max_relative_standard_error);
  if (o.max_iterations < 1) BadOption("max_iterations", o.max_iterations, "an integer >= 1");
  positive("function_tolerance", o.function_tolerance);
  if (o.num_threads < 1) BadOption("num_threads", o.num_threads, "an integer >= 1");
  const bool any = std::any_of(o.fit.begin(), o.fit.end(), [](bool b) { return b; });
  if (!any) {
    throw std::invalid_argument("SysidOptions.fit: no parameter is fitted; expected at least one");
  }
  const int kf = static_cast<int>(Parameter::kThrustCoefficient);
  const int mass = static_cast<int>(Parameter::kMass);
  if (o.fit[kf] && o.fit[mass]) {
    throw std::invalid_argument(
        "SysidOptions.fit: kf and mass are both fitted, but motion alone determines only kf/m; "
        "hold one of them (the anchor, usually the mass from a scale)");
  }
  for (Parameter p : kAllParameters) {
    const double v = GetParameter(start, p);
    if (o.fit[static_cast<int>(p)] && !(v != 0.0)) {
      throw std::invalid_argument(std::string("SysidOptions.fit: parameter ") + ParameterName(p) +
                                  " starts at " + Num(v) +
                                  " in the starting vehicle: a fitted parameter needs a non-zero "
                                  "starting value (it is fitted as a multiple of it)");
    }
  }
}

// --- segments --------------------------------------------------------------------------------

struct NodeMeasurement {
  bool has_pose{false};
  Eigen::Vector3d p{Eigen::Vector3d::Zero()};
  Eigen::Quaterniond q{Eigen::Quaterniond::Identity()};
  bool has_gyro{false};
  Eigen::Vector3d gyro{Eigen::Vector3d::Zero()};
  int offset{0};  // first residual of this node
};

struct Segment {
  int log{0};
  PredictionPlan plan;
  std::vector<double> node_t;
  std::vector<NodeMeasurement> meas;  // per node
  int num_residuals{0};
  int num_poses{0};
  int num_gyro{0};
  // Parameter blocks of the segment's initial state.
  double p0[3]{0, 0, 0};
  double v0[3]{0, 0, 0};
  double q0[4]{1, 0, 0, 0};  // w x y z (ceres::QuaternionManifold order)
  double w0[3]{0, 0, 0};
};

struct Node {
  double t{0.0};
  int pose{-1};  // sample index with a usable pose
  int gyro{-1};  // sample index with a usable gyro reading
};

// Builds the segments of one log.
std::vector<Segment> BuildSegments(int log_index, const FlightData& data,
                                   const DataQualityReport& quality,
                                   const model::VehicleParameters& start,
                                   const SysidOptions& o) {
  const std::vector<FlightSample>& s = data.samples;
  // Commands, resolved to squared speeds.
  std::vector<double> tc;
  std::vector<Eigen::Vector4d> cmd;
  for (const FlightSample& x : s) {
    if (!x.command) continue;
    Eigen::Vector4d w2;
    for (int i = 0; i < 4; ++i) {
      const size_t k = static_cast<size_t>(i);
      w2(i) = x.command->squared_speeds
                  ? (*x.command->squared_speeds)[k]
                  : model::SteadyStateSquaredSpeed(start, (*x.command->duty)[k],
                                                   x.command->battery_voltage);
    }
    if (!tc.empty() && tc.back() == x.t) {
      cmd.back() = w2;  // the later of two commands at one time wins
    } else {
      tc.push_back(x.t);
      cmd.push_back(w2);
    }
  }
  std::vector<Segment> out;
  if (tc.empty()) return out;
  // Unknown-command intervals: before the first, after the last (held one period), gaps.
  std::vector<TimeInterval> gaps = quality.command_gaps;
  gaps.push_back({-kInf, tc.front()});
  gaps.push_back({tc.back() + std::max(quality.command_period, 0.0), kInf});
  auto command_at = [&](double t) -> const Eigen::Vector4d& {
    const auto it = std::upper_bound(tc.begin(), tc.end(), t);
    return cmd[static_cast<size_t>(std::max<std::ptrdiff_t>(it - tc.begin() - 1, 0))];
  };

  // Nodes: distinct sample times.
  std::vector<Node> nodes;
  for (size_t i = 0; i < s.size(); ++i) {
    if (nodes.empty() || s[i].t != nodes.back().t) nodes.push_back(Node{s[i].t, -1, -1});
    if (quality.pose_usable[i]) nodes.back().pose = static_cast<int>(i);
    if (quality.gyro_usable[i]) nodes.back().gyro = static_cast<int>(i);
  }
  auto first_node_at_or_after = [&](double t) {
    return static_cast<size_t>(
        std::lower_bound(nodes.begin(), nodes.end(), t,
                         [](const Node& n, double v) { return n.t < v; }) -
        nodes.begin());
  };

  size_t i = 0;
  while (i < nodes.size()) {
    if (nodes[i].pose < 0) {
      ++i;
      continue;
    }
    const double t0 = nodes[i].t;
    const double ta = t0 - o.motor_warmup;
    double tb = t0 + o.segment_duration;
    bool restart = false;
    for (const TimeInterval& g : gaps) {
      if (!(g.begin < tb && g.end > ta)) continue;  // no overlap with (ta, tb)
      if (g.begin < t0) {
        // The warm-up or the start lies in a gap: start again after it.
        i = std::max(i + 1, first_node_at_or_after(g.end + o.motor_warmup));
        restart = true;
        break;
      }
      tb = std::min(tb, g.begin);  // the command at g.begin is known; after it, not
    }
    if (restart) continue;
    size_t j = i;
    while (j + 1 < nodes.size() && nodes[j + 1].t <= tb) ++j;
    Segment seg;
    seg.log = log_index;
    for (size_t k = i; k <= j; ++k) {
      NodeMeasurement m;
      if (nodes[k].pose >= 0) {
        m.has_pose = true;
        m.p = s[static_cast<size_t>(nodes[k].pose)].pose->p_W;
        m.q = s[static_cast<size_t>(nodes[k].pose)].pose->q_WB;
        ++seg.num_poses;
      }
      if (nodes[k].gyro >= 0) {
        m.has_gyro = true;
        m.gyro = *s[static_cast<size_t>(nodes[k].gyro)].gyro;
        ++seg.num_gyro;
      }
      m.offset = seg.num_residuals;
      seg.num_residuals += (m.has_pose ? 6 : 0) + (m.has_gyro ? 3 : 0);
      seg.node_t.push_back(nodes[k].t);
      seg.meas.push_back(m);
    }
    const size_t next = j + 1;
    if (seg.num_poses < o.min_poses_per_segment || j == i) {
      i = next;
      continue;
    }
    // Warm-up: the commands over [ta, t0), exactly (no substeps needed for a linear lag).
    seg.plan.warmup_initial_command = command_at(ta);
    {
      double t = ta;
      auto it = std::upper_bound(tc.begin(), tc.end(), ta);
      while (t < t0) {
        const double t_next = (it != tc.end() && *it < t0) ? *it : t0;
        if (t_next > t) {
          PredictionStep st;
          st.dt = t_next - t;
          st.command = command_at(t);
          seg.plan.warmup.push_back(st);
        }
        t = t_next;
        if (it != tc.end() && *it < t0) ++it;
      }
    }
    // Body steps between nodes, each split into substeps no longer than max_step.
    for (size_t k = 0; k + 1 < seg.node_t.size(); ++k) {
      const double dt = seg.node_t[k + 1] - seg.node_t[k];
      const int sub = std::max(1, static_cast<int>(std::ceil(dt / o.max_step - 1e-9)));
      const Eigen::Vector4d& c = command_at(seg.node_t[k]);
      for (int q = 0; q < sub; ++q) {
        PredictionStep st;
        st.dt = dt / sub;
        st.command = c;
        st.node = (q == sub - 1) ? static_cast<int>(k + 1) : -1;
        seg.plan.steps.push_back(st);
      }
    }
    seg.plan.num_nodes = static_cast<int>(seg.node_t.size());
    // Initial state: pose at node 0, velocity from a local fit, rates from the gyro.
    const NodeMeasurement& m0 = seg.meas.front();
    for (int a = 0; a < 3; ++a) seg.p0[a] = m0.p(a);
    seg.q0[0] = m0.q.w();
    seg.q0[1] = m0.q.x();
    seg.q0[2] = m0.q.y();
    seg.q0[3] = m0.q.z();
    {
      std::vector<std::pair<double, Eigen::Vector3d>> pts;
      for (size_t k = 0; k < seg.meas.size(); ++k) {
        if (seg.meas[k].has_pose && seg.node_t[k] - t0 <= 0.1) {
          pts.emplace_back(seg.node_t[k] - t0, seg.meas[k].p);
        }
      }
      const int cols = pts.size() >= 4 ? 3 : 2;
      Eigen::MatrixXd A(pts.size(), cols);
      Eigen::MatrixXd b(pts.size(), 3);
      for (size_t k = 0; k < pts.size(); ++k) {
        A(static_cast<Eigen::Index>(k), 0) = 1.0;
        A(static_cast<Eigen::Index>(k), 1) = pts[k].first;
        if (cols == 3) A(static_cast<Eigen::Index>(k), 2) = pts[k].first * pts[k].first;
        b.row(static_cast<Eigen::Index>(k)) = pts[k].second.transpose();
      }
      const Eigen::MatrixXd x = A.colPivHouseholderQr().solve(b);
      for (int a = 0; a < 3; ++a) seg.v0[a] = x(1, a);
    }
    for (const NodeMeasurement& m : seg.meas) {
      if (m.has_gyro) {
        for (int a = 0; a < 3; ++a) seg.w0[a] = m.gyro(a);
        break;
      }
    }
    out.push_back(std::move(seg));
    i = next;
  }
  return out;
}

// --- cost ------------------------------------------------------------------------------------

struct Weights {
  double position{1.0};  // 1 / sigma
  double attitude{1.0};
  double gyro{1.0};
};

struct SegmentResidual {
  const Segment* seg;
  const model::VehicleParameters* start;
  const Weights* weights;

  template <typename T>
  PlantCoefficients<T> Coefficients(const T* x) const {
    using std::exp;
    PlantCoefficients<T> c;
    c.kf = T(start->rotor.kf) * exp(x[0]);
    c.km = T(start->rotor.km) * exp(x[1]);
    c.ixx = T(start->inertia(0, 0)) * exp(x[2]);
    c.iyy = T(start->inertia(1, 1)) * exp(x[3]);
    c.izz = T(start->inertia(2, 2)) * exp(x[4]);
    c.tau = T(start->rotor.time_constant) * exp(x[5]);
    c.mass = T(start->mass) * exp(x[6]);
    c.instant_motors = !(start->rotor.time_constant > 0.0);
    return c;
  }

  template <typename T>
  bool operator()(const T* p0, const T* v0, const T* q0, const T* w0, const T* x, const T* bias,
                  T* r) const {
    BodyState<T> s0;
    for (int a = 0; a < 3; ++a) {
      s0.p_W(a) = p0[a];
      s0.v_W(a) = v0[a];
      s0.w_B(a) = w0[a];
    }
    for (int a = 0; a < 4; ++a) s0.q_WB(a) = q0[a];
    const PlantCoefficients<T> c = Coefficients(x);
    const double wp = weights->position, wa = weights->attitude, wg = weights->gyro;
    PredictSegment(seg->plan, *start, c, s0, [&](int node, const BodyState<T>& s) {
      const NodeMeasurement& m = seg->meas[static_cast<size_t>(node)];
      T* out = r + m.offset;
      if (m.has_pose) {
        for (int a = 0; a < 3; ++a) out[a] = (s.p_W(a) - T(m.p(a))) * T(wp);
        // Attitude error: 2 vec(conj(q_meas) (x) q_pred), sign fixed to the short way.
        const T aw(m.q.w()), ax(-m.q.x()), ay(-m.q.y()), az(-m.q.z());
        const T bw = s.q_WB(0), bx = s.q_WB(1), by = s.q_WB(2), bz = s.q_WB(3);
        const T ew = aw * bw - ax * bx - ay * by - az * bz;
        T ex = aw * bx + ax * bw + ay * bz - az * by;
        T ey = aw * by - ax * bz + ay * bw + az * bx;
        T ez = aw * bz + ax * by - ay * bx + az * bw;
        const T sign = ew < T(0.0) ? T(-2.0 * wa) : T(2.0 * wa);
        out[3] = ex * sign;
        out[4] = ey * sign;
        out[5] = ez * sign;
        out += 6;
      }
      if (m.has_gyro) {
        for (int a = 0; a < 3; ++a) out[a] = (s.w_B(a) + bias[a] - T(m.gyro(a))) * T(wg);
      }
    });
    return true;
  }
};

using SegmentCost = ceres::AutoDiffCostFunction<SegmentResidual, ceres::DYNAMIC, 3, 3, 4, 3,
                                                kNumParameters, 3>;

// Unweighted residual sums per channel over all segments.
struct ChannelSums {
  double position{0.0}, attitude{0.0}, gyro{0.0};
  int n_pose{0}, n_gyro{0};
};

ChannelSums EvaluateChannels(const std::vector<Segment>& segments,
                             const model::VehicleParameters& start, const double* x,
                             const std::vector<std::array<double, 3>>& bias) {
  ChannelSums sums;
  const Weights unit;
  for (const Segment& seg : segments) {
    SegmentResidual f{&seg, &start, &unit};
    std::vector<double> r(static_cast<size_t>(seg.num_residuals));
    f(seg.p0, seg.v0, seg.q0, seg.w0, x, bias[static_cast<size_t>(seg.log)].data(), r.data());
    for (const NodeMeasurement& m : seg.meas) {
      const double* o = r.data() + m.offset;
      if (m.has_pose) {
        sums.position += o[0] * o[0] + o[1] * o[1] + o[2] * o[2];
        sums.attitude += o[3] * o[3] + o[4] * o[4] + o[5] * o[5];
        ++sums.n_pose;
        o += 6;
      }
      if (m.has_gyro) {
        sums.gyro += o[0] * o[0] + o[1] * o[1] + o[2] * o[2];
        ++sums.n_gyro;
      }
    }
  }
  return sums;
}

double Rms(double sum, int count) {
  return count > 0 ? std::sqrt(sum / (3.0 * count)) : 0.0;
}

class ProgressCallback : public ceres::IterationCallback {
 public:
  ProgressCallback(const std::function<void(const SysidProgress&)>& f, int pass)
      : f_(f), pass_(pass) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (f_) f_(SysidProgress{pass_, s.iteration, s.cost});
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const std::function<void(const SysidProgress&)>& f_;
  int pass_;
};

}  // namespace

SysidResult RunSysid(const std::vector<FlightData>& logs, const model::VehicleParameters& start,
                     const SysidOptions& o) {
  if (logs.empty()) {
    throw std::invalid_argument("RunSysid: no flight logs given; expected at least one");
  }
  model::ValidateVehicle(start);
  ValidateOptions(o, start);

  SysidResult result;
  result.start = start;
  result.fitted = start;
  for (Parameter p : kAllParameters) {
    ParameterEstimate& e = result.estimates[static_cast<size_t>(p)];
    e.parameter = p;
    e.fitted = o.fit[static_cast<int>(p)];
    e.start = e.value = GetParameter(start, p);
    e.standard_error = e.fitted ? NAN : 0.0;
    if (e.fitted) result.fitted_parameters.push_back(p);
  }

  // Data checks and segments.
  std::vector<Segment> segments;
  for (size_t l = 0; l < logs.size(); ++l) {
    const DataQualityReport q = CheckFlightData(logs[l], o.quality);
    result.issues.insert(result.issues.end(), q.issues.begin(), q.issues.end());
    if (q.rejected()) continue;
    std::vector<Segment> s = BuildSegments(static_cast<int>(l), logs[l], q, start, o);
    if (s.empty()) {
      DataIssue issue;
      issue.kind = IssueKind::kTooLittleData;
      issue.severity = IssueSeverity::kError;
      issue.source = logs[l].source;
      issue.channel = "segments";
      issue.message = "no usable prediction segment (each needs " +
                      std::to_string(o.min_poses_per_segment) + " poses within " +
                      Num(o.segment_duration) + " s after " + Num(o.motor_warmup) +
                      " s of gap-free motor commands)";
      result.issues.push_back(issue);
      continue;
    }
    for (Segment& seg : s) segments.push_back(std::move(seg));
  }
  const bool rejected = std::any_of(result.issues.begin(), result.issues.end(),
                                    [](const DataIssue& i) {
                                      return i.severity == IssueSeverity::kError;
                                    });
  if (rejected) {
    result.status = SysidStatus::kRejected;
    for (const DataIssue& i : result.issues) {
      if (i.severity == IssueSeverity::kError) {
        result.message = "data rejected: " + i.source + ": " + i.message;
        break;
      }
    }
    return result;
  }
  result.num_segments = static_cast<int>(segments.size());

  // Problem.
  Weights weights{1.0 / o.position_sigma, 1.0 / o.attitude_sigma, 1.0 / o.gyro_sigma};
  std::array<double, kNumParameters> x{};
  x.fill(0.0);
  std::vector<std::array<double, 3>> bias(logs.size(), {0.0, 0.0, 0.0});
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  for (Segment& seg : segments) {
    result.num_residuals += seg.num_residuals;
    auto* cost = new SegmentCost(new SegmentResidual{&seg, &start, &weights}, seg.num_residuals);
    problem.AddResidualBlock(cost, nullptr, seg.p0, seg.v0, seg.q0, seg.w0, x.data(),
                             bias[static_cast<size_t>(seg.log)].data());
    problem.SetManifold(seg.q0, new ceres::QuaternionManifold);
  }
  std::vector<int> held;
  for (int k = 0; k < kNumParameters; ++k) {
    if (!o.fit[static_cast<size_t>(k)]) held.push_back(k);
  }
  problem.SetManifold(x.data(), new ceres::SubsetManifold(kNumParameters, held));
  std::vector<double*> bias_blocks;
  for (auto& b : bias) {
    if (problem.HasParameterBlock(b.data())) {
      bias_blocks.push_back(b.data());
      if (!o.fit_gyro_bias) problem.SetParameterBlockConstant(b.data());
    }
  }

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = o.function_tolerance;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-12;
  so.num_threads = o.num_threads;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;

  const auto t_solve = std::chrono::steady_clock::now();
  ceres::Solver::Summary summary;
  auto solve = [&](int pass) {
    ProgressCallback cb(o.progress, pass);
    ceres::Solver::Options pass_options = so;
    pass_options.callbacks = {&cb};
    ceres::Solve(pass_options, &problem, &summary);
    result.iterations += static_cast<int>(summary.iterations.size());
  };

  // Pass 0: the starting model.
  problem.SetParameterBlockConstant(x.data());
  solve(0);
  result.initial_cost = summary.initial_cost;
  const ChannelSums start_sums = EvaluateChannels(segments, start, x.data(), bias);
  problem.SetParameterBlockVariable(x.data());

  // Pass 1 and re-weighted passes.
  int pass = 1;
  solve(pass);
  for (int k = 0; k < o.reweighting_passes && summary.IsSolutionUsable(); ++k) {
    const ChannelSums s = EvaluateChannels(segments, start, x.data(), bias);
    const double sp = Rms(s.position, s.n_pose), sa = Rms(s.attitude, s.n_pose),
                 sg = Rms(s.gyro, s.n_gyro);
    if (sp > 0.0) weights.position = 1.0 / sp;
    if (sa > 0.0) weights.attitude = 1.0 / sa;
    if (sg > 0.0) weights.gyro = 1.0 / sg;
    solve(++pass);
  }
  result.solve_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_solve).count();
  result.final_cost = summary.final_cost;
  result.position_sigma = 1.0 / weights.position;
  result.attitude_sigma = 1.0 / weights.attitude;
  result.gyro_sigma = 1.0 / weights.gyro;
  const bool converged = summary.termination_type == ceres::CONVERGENCE;

  // Estimates.
  for (Parameter p : kAllParameters) {
    const size_t k = static_cast<size_t>(p);
    ParameterEstimate& e = result.estimates[k];
    e.value = e.start * std::exp(x[k]);
    SetParameter(result.fitted, p, e.value);
  }
  result.gyro_bias.clear();
  for (const auto& b : bias) result.gyro_bias.emplace_back(b[0], b[1], b[2]);
  result.gyro_bias_standard_error.assign(logs.size(), Eigen::Vector3d::Constant(NAN));

  // Residuals per channel.
  const ChannelSums fit_sums = EvaluateChannels(segments, start, x.data(), bias);
  result.residuals = {
      {"position", "m", start_sums.n_pose, Rms(start_sums.position, start_sums.n_pose),
       Rms(fit_sums.position, fit_sums.n_pose)},
      {"attitude", "rad", start_sums.n_pose, Rms(start_sums.attitude, start_sums.n_pose),
       Rms(fit_sums.attitude, fit_sums.n_pose)},
      {"gyro", "rad/s", start_sums.n_gyro, Rms(start_sums.gyro, start_sums.n_gyro),
       Rms(fit_sums.gyro, fit_sums.n_gyro)},
  };
  int free_params = static_cast<int>(result.fitted_parameters.size()) +
                    (o.fit_gyro_bias ? 3 * static_cast<int>(bias_blocks.size()) : 0) +
                    12 * result.num_segments;
  const int dof = std::max(result.num_residuals - free_params, 1);
  result.reduced_chi_square = 2.0 * summary.final_cost / dof;

  // Covariance of the shared parameters, segment states marginalized.
  const auto t_cov = std::chrono::steady_clock::now();
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::SPARSE_QR;
  co.num_threads = o.num_threads;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{x.data(), x.data()}};
  if (o.fit_gyro_bias) {
    for (double* b : bias_blocks) blocks.emplace_back(b, b);
  }
  const bool have_covariance = summary.IsSolutionUsable() && covariance.Compute(blocks, &problem);
  result.covariance_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_cov).count();
  if (have_covariance) {
    Eigen::Matrix<double, kNumParameters, kNumParameters, Eigen::RowMajor> C;
    covariance.GetCovarianceBlock(x.data(), x.data(), C.data());
    C *= result.reduced_chi_square;
    const int nf = static_cast<int>(result.fitted_parameters.size());
    result.correlation.resize(nf, nf);
    for (int a = 0; a < nf; ++a) {
      const int ia = static_cast<int>(result.fitted_parameters[static_cast<size_t>(a)]);
      for (int b = 0; b < nf; ++b) {
        const int ib = static_cast<int>(result.fitted_parameters[static_cast<size_t>(b)]);
        result.correlation(a, b) = C(ia, ib) / std::sqrt(C(ia, ia) * C(ib, ib));
      }
    }
    for (Parameter p : result.fitted_parameters) {
      const size_t k = static_cast<size_t>(p);
      ParameterEstimate& e = result.estimates[k];
      // Delta method: value = start exp(x), d value / dx = value.
      e.standard_error = std::abs(e.value) * std::sqrt(std::max(C(static_cast<int>(k),
                                                                  static_cast<int>(k)), 0.0));
      const double rel = e.standard_error / std::abs(e.value);
      if (!(rel <= o.max_relative_standard_error)) {
        DataIssue issue;
        issue.kind = IssueKind::kPoorlyDetermined;
        issue.source = "fit";
        issue.channel = ParameterName(p);
        issue.message = std::string(ParameterName(p)) + " = " + Num(e.value) + " +- " +
                        Num(e.standard_error) + " " + ParameterUnit(p) + " (" +
                        Num(100.0 * rel) + " % relative standard error, more than " +
                        Num(100.0 * o.max_relative_standard_error) +
                        " %): these logs do not excite it enough";
        result.issues.push_back(issue);
      }
    }
    if (o.fit_gyro_bias) {
      for (size_t l = 0, k = 0; l < bias.size(); ++l) {
        if (!problem.HasParameterBlock(bias[l].data())) continue;
        Eigen::Matrix<double, 3, 3, Eigen::RowMajor> B;
        covariance.GetCovarianceBlock(bias_blocks[k], bias_blocks[k], B.data());
        result.gyro_bias_standard_error[l] =
            (B.diagonal() * result.reduced_chi_square).cwiseMax(0.0).cwiseSqrt();
        ++k;
      }
    }
  } else if (summary.IsSolutionUsable()) {
    DataIssue issue;
    issue.kind = IssueKind::kNotIdentifiable;
    issue.source = "fit";
    issue.channel = "covariance";
    issue.message =
        "the covariance of the fitted parameters could not be computed (rank-deficient "
        "Jacobian): some combination of them is not excited by these logs; hold the poorly "
        "excited parameters (e.g. izz without yaw-and-pitch motion) or fly richer manoeuvres";
    result.issues.push_back(issue);
  }

  try {
    model::ValidateVehicle(result.fitted);
  } catch (const std::invalid_argument& e) {
    DataIssue issue;
    issue.kind = IssueKind::kImplausibleFit;
    issue.source = "fit";
    issue.channel = "vehicle";
    issue.message = std::string("the fitted vehicle is not valid: ") + e.what();
    result.issues.push_back(issue);
  }

  // Predictions for plots.
  if (o.keep_predictions) {
    const PlantCoefficients<double> c = CoefficientsOf(result.fitted);
    for (size_t si = 0; si < segments.size(); ++si) {
      const Segment& seg = segments[si];
      BodyState<double> s0;
      s0.p_W = Eigen::Vector3d(seg.p0);
      s0.v_W = Eigen::Vector3d(seg.v0);
      s0.w_B = Eigen::Vector3d(seg.w0);
      s0.q_WB = Eigen::Vector4d(seg.q0);
      const Eigen::Vector3d b(bias[static_cast<size_t>(seg.log)].data());
      PredictSegment(seg.plan, result.fitted, c, s0, [&](int node, const BodyState<double>& s) {
        const NodeMeasurement& m = seg.meas[static_cast<size_t>(node)];
        PredictionSample ps;
        ps.log = seg.log;
        ps.segment = static_cast<int>(si);
        ps.t = seg.node_t[static_cast<size_t>(node)];
        const Eigen::Quaterniond q(s.q_WB(0), s.q_WB(1), s.q_WB(2), s.q_WB(3));
        ps.predicted_position = s.p_W;
        ps.predicted_rpy = model::RpyFromRotation(q.toRotationMatrix());
        ps.predicted_gyro = s.w_B + b;
        if (m.has_pose) {
          ps.measured_position = m.p;
          ps.measured_rpy = model::RpyFromRotation(m.q.toRotationMatrix());
        }
        if (m.has_gyro) ps.measured_gyro = m.gyro;
        if (m.has_pose || m.has_gyro) result.predictions.push_back(ps);
      });
    }
  }

  if (!converged) {
    result.status = SysidStatus::kNotConverged;
    result.message = "the solver stopped without converging: " + summary.message;
  } else if (!result.issues.empty()) {
    result.status = SysidStatus::kFlagged;
    result.message = "fit converged with " + std::to_string(result.issues.size()) +
                     " issue(s); first: " + result.issues.front().message;
  } else {
    result.status = SysidStatus::kConverged;
    result.message = "fit converged on " + std::to_string(result.num_segments) + " segments";
  }
  return result;
}

}  // namespace clutterfly::sysid
