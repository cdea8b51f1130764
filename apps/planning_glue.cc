#include "planning_glue.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>

#include "clutterfly/environment/environment.h"
#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/planning/pipeline.h"
#include "clutterfly/planning/safety_certificate.h"
#include "clutterfly/regions/region_set_io.h"
#include "clutterfly/regions/seeding.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::cli {
namespace {

using Json = nlohmann::ordered_json;

/** Peak speed (m/s) a plan is timed to when neither --speed nor --duration is given. */
constexpr double kDefaultPeakSpeed = 1.0;

}  // namespace

void AddPlanFlags(CLI::App* command, PlanFlags* flags) {
  auto* speed = command->add_option("--speed", flags->speed,
                                    "Retime the plan uniformly to this peak speed (m/s; default 1)");
  command->add_option("--duration", flags->duration, "Retime the plan uniformly to this total duration (s)")
      ->excludes(speed);
  command->add_option("--pieces", flags->pieces, "Number of pieces (0: chosen from the region graph)")
      ->capture_default_str();
  command->add_option("--mode", flags->mode,
                      "Formulation: 'tight' (convex hull over the region graph) or 'paper' (the "
                      "paper's big-M SOS MISOCP, degree 3)")
      ->capture_default_str()
      ->check(CLI::IsMember({"tight", "paper"}));
  command->add_option("--branching", flags->branching,
                      "Tight mode: split the piece whose region copies lie farthest apart into two "
                      "groups ('spread'), or fix/forbid the most ambiguous piece's likeliest region "
                      "('most-ambiguous')")
      ->capture_default_str()
      ->check(CLI::IsMember({"spread", "most-ambiguous"}));
  command->add_option("--time-limit", flags->time_limit, "Branch-and-bound time limit (s)")->capture_default_str();
  command->add_option("--gap", flags->gap, "Stop at this relative optimality gap")->capture_default_str();
  command->add_option("--regions", flags->regions_file, "Reuse regions saved by 'clutterfly regions -o'");
  command->add_option("--max-regions", flags->max_regions, "Most IRIS regions to grow")->capture_default_str();
  command->add_option("--coverage", flags->coverage, "Stop growing regions at this free-space coverage")
      ->capture_default_str();
  command->add_option("--threads", flags->threads,
                      "Threads for growing regions and for the branch-and-bound (0: all cores)")
      ->capture_default_str();
  command->add_option("--tracking-margin", flags->tracking_margin,
                      "Plan and certify against obstacles inflated by the vehicle radius plus this "
                      "allowance for tracking error (m; 0: the radius alone, as in the paper)")
      ->capture_default_str();
  command->add_option("--require-margin", flags->require_margin,
                      "Certificate: every piece keeps this distance (m) from the faces of its region, "
                      "beyond the inflation")
      ->capture_default_str();
}

const char* ToString(PlanOutcome::Status s) {
  switch (s) {
    case PlanOutcome::Status::kCertified: return "certified";
    case PlanOutcome::Status::kInfeasible: return "infeasible";
    case PlanOutcome::Status::kTimeLimit: return "time_limit";
    case PlanOutcome::Status::kCertificateFailed: return "certificate_failed";
  }
  return "unknown";
}

int ExitCodeOf(PlanOutcome::Status s) {
  switch (s) {
    case PlanOutcome::Status::kCertified: return kSuccess;
    case PlanOutcome::Status::kInfeasible: return kInfeasible;
    case PlanOutcome::Status::kTimeLimit: return kTimeLimit;
    case PlanOutcome::Status::kCertificateFailed: return kCertificateFailed;
  }
  return kInternalError;
}

PlanOutcome RunPlan(const environment::Environment& env, const std::string& source,
                    const PlanFlags& flags, Progress& progress) {
  if (!(flags.time_limit > 0.0)) throw std::invalid_argument("--time-limit: expected a positive number of seconds");
  if (!(flags.gap >= 0.0)) throw std::invalid_argument("--gap: expected a relative gap >= 0");
  if (flags.pieces < 0) throw std::invalid_argument("--pieces: expected 0 (automatic) or a positive count");
  if (!(flags.require_margin >= 0.0) || !std::isfinite(flags.require_margin)) {
    throw std::invalid_argument("--require-margin: expected a distance >= 0 in metres");
  }
  if (!(flags.tracking_margin >= 0.0) || !std::isfinite(flags.tracking_margin)) {
    throw std::invalid_argument("--tracking-margin: expected a distance >= 0 in metres");
  }
  if (flags.mode != "tight" && flags.mode != "paper") {
    throw std::invalid_argument("--mode: '" + flags.mode + "', expected 'tight' or 'paper'");
  }
  if (flags.branching != "spread" && flags.branching != "most-ambiguous") {
    throw std::invalid_argument("--branching: '" + flags.branching +
                                "', expected 'spread' or 'most-ambiguous'");
  }
  PlanOutcome out;
  io::EnvironmentReference ref;
  ref.source = source;
  ref.name = env.name;
  ref.vehicle_radius = env.vehicle_radius;
  ref.start = env.start;
  ref.goal = env.goal;
  ref.waypoints = env.waypoints;
  ref.bounds = env.bounds;
  out.record.environment = ref;

  planning::PipelineOptions po;
  std::optional<regions::RegionSet> loaded;
  if (!flags.regions_file.empty()) {
    loaded = regions::LoadRegionSet(flags.regions_file);
    po.regions = &*loaded;
    progress.Stage(fmt::format("using {} regions from {}", loaded->size(), flags.regions_file));
  } else {
    progress.Stage(fmt::format("growing IRIS regions ({} obstacles inflated by {} + {} tracking margin)",
                               env.obstacles.size(), Metres(env.vehicle_radius),
                               Metres(flags.tracking_margin)));
  }
  po.tracking_margin = flags.tracking_margin;
  po.segmentation.max_regions = flags.max_regions;
  po.segmentation.coverage_target = flags.coverage;
  po.segmentation.num_threads = flags.threads;
  po.segmentation.progress = [&progress, &flags](const regions::SegmentationProgress& p) {
    progress.Fraction(p.coverage, flags.coverage,
                      fmt::format("{} regions, {:.0f} % covered{}", p.regions, 100 * p.coverage,
                                  p.connected ? ", connected" : ""));
  };
  po.planner.formulation = flags.mode == "paper" ? planning::Formulation::kPaper : planning::Formulation::kTight;
  po.planner.num_pieces = flags.pieces;
  // The branch-and-bound solves two children at a time: more threads than 2 do not help.
  po.planner.threads =
      std::clamp(flags.threads > 0 ? flags.threads
                                   : static_cast<int>(std::thread::hardware_concurrency()),
                 1, 2);
  po.planner.tight_branching = flags.branching == "spread" ? planning::AssignmentBranching::kSpread
                                                           : planning::AssignmentBranching::kMostAmbiguous;
  // Cubic C2 pieces at rest at both ends have little freedom: the paper's mode needs more pieces
  // per leg than the degree-5 tight mode to find a chain through the same regions.
  if (po.planner.formulation == planning::Formulation::kPaper) po.planner.extra_pieces_per_leg = 3;
  po.planner.relative_gap = flags.gap;
  po.planner.time_limit = flags.time_limit;
  std::string stage;
  po.planner.progress = [&](const planning::PlanProgress& p) {
    if (p.stage != stage) {
      stage = p.stage;
      progress.Stage(stage == "assignment"
                         ? fmt::format("assigning pieces to regions ({} formulation, limit {})", flags.mode,
                                       Seconds(flags.time_limit))
                         : stage);
    }
    if (stage == "assignment") {
      progress.Fraction(std::min(p.bnb.elapsed_seconds, flags.time_limit), flags.time_limit,
                        fmt::format("{} nodes, gap {}", p.bnb.nodes_explored,
                                    std::isfinite(p.bnb.gap) ? fmt::format("{:.2g} %", 100 * p.bnb.gap) : "-"));
    }
  };
  planning::PipelineResult r;
  try {
    r = planning::PlanThroughEnvironment(env, po);
  } catch (const std::invalid_argument& e) {
    if (flags.tracking_margin <= 0.0) throw;
    // A start, goal or waypoint in the margin band is free at the radius but not at the radius
    // plus the margin: say so, with the way out.
    throw std::invalid_argument(fmt::format(
        "{} (obstacles inflated by the vehicle radius plus a {} tracking margin; a smaller "
        "--tracking-margin, or 0, plans closer to them)",
        e.what(), Metres(flags.tracking_margin)));
  }
  progress.Finish();
  const planning::PlanResult& plan = r.plan;
  const planning::PlanStatistics& st = plan.stats;
  out.regions = r.regions;
  out.regions_seconds = r.inflation_seconds + r.segmentation_seconds;
  out.plan_seconds = st.assignment_seconds + st.polish_seconds;
  out.certificate_seconds = st.certificate_seconds;
  out.total_seconds = r.total_seconds;
  for (const auto& reg : r.regions.regions()) {
    io::RegionRecord rec;
    rec.A = reg.polytope.A();
    rec.b = reg.polytope.b();
    rec.C = reg.ellipsoid.C();
    rec.d = reg.ellipsoid.d();
    rec.seed = reg.seed;
    rec.seed_kind = reg.seed_kind;
    out.record.regions.push_back(std::move(rec));
  }
  Json& stats = out.record.planner;
  stats["status"] = planning::ToString(plan.status);
  stats["formulation"] = planning::ToString(po.planner.formulation);
  stats["regions"] = st.num_regions;
  stats["pieces"] = st.num_pieces;
  stats["binaries"] = st.binaries;
  stats["nodes"] = st.nodes;
  stats["cost"] = st.cost;
  stats["lower_bound"] = st.lower_bound;
  stats["root_bound"] = st.root_bound;
  stats["gap"] = st.gap;
  stats["polished"] = st.polished;
  if (!st.polish_message.empty()) stats["polish"] = st.polish_message;
  stats["tracking_margin_m"] = flags.tracking_margin;
  stats["time_regions_s"] = out.regions_seconds;
  stats["time_assignment_s"] = st.assignment_seconds;
  stats["time_polish_s"] = st.polish_seconds;
  stats["time_certificate_s"] = st.certificate_seconds;
  stats["time_total_s"] = r.total_seconds;
  if (!flags.regions_file.empty()) stats["regions_file"] = flags.regions_file;
  progress.Note(fmt::format("{} regions, {}: {} in {}", r.regions.size(), planning::ToString(plan.status),
                            plan.message.empty() ? "done" : plan.message, Seconds(r.total_seconds)));

  io::CertificateRecord cert;
  cert.status = plan.certificate.certified ? "certified" : (plan.trajectory.empty() ? "not_checked" : "failed");
  cert.min_margin = plan.certificate.pieces_checked > 0 ? plan.certificate.min_face_slack
                                                        : std::numeric_limits<double>::quiet_NaN();
  cert.pieces_checked = plan.certificate.pieces_checked;
  cert.faces_checked = plan.certificate.faces_checked;
  cert.message = plan.certificate.summary;
  switch (plan.status) {
    case planning::PlanStatus::kOptimal:
    case planning::PlanStatus::kFeasible:
      out.status = PlanOutcome::Status::kCertified;
      break;
    case planning::PlanStatus::kInfeasible:
      out.status = PlanOutcome::Status::kInfeasible;
      out.message = "infeasible: " + plan.message;
      if (flags.tracking_margin > 0.0) {
        out.message += fmt::format(" (obstacles were inflated by the radius plus a {} tracking "
                                   "margin; --tracking-margin 0 plans against the radius alone)",
                                   Metres(flags.tracking_margin));
      }
      break;
    case planning::PlanStatus::kTimeLimit:
      out.status = PlanOutcome::Status::kTimeLimit;
      out.message = fmt::format("the time limit ({}) passed without a certified trajectory{}",
                                Seconds(flags.time_limit), plan.message.empty() ? "" : ": " + plan.message);
      break;
    case planning::PlanStatus::kCertificateFailed:
      out.status = PlanOutcome::Status::kCertificateFailed;
      out.message = "certificate failed: " + plan.certificate.summary;
      break;
    case planning::PlanStatus::kNumericalError:
      throw std::runtime_error("planner: numerical failure without a solution: " + plan.message);
  }
  if (out.status == PlanOutcome::Status::kCertified) {
    out.record.piece_regions = plan.piece_regions;
    if (flags.require_margin > 0.0) {
      // The user's stricter demand, checked by the planner's certificate with a negative
      // allowance: every piece keeps require_margin from every face of its region.
      std::vector<geometry::HPolytope> polytopes;
      for (const auto& reg : r.regions.regions()) polytopes.push_back(reg.polytope);
      planning::SafetyCertificateOptions strict;
      strict.tolerance = -flags.require_margin;
      const planning::SafetyReport report = planning::CertifyTrajectory(
          plan.trajectory, plan.piece_regions, polytopes, r.inflated_obstacles, env.bounds, strict);
      if (!report.certified) {
        out.status = PlanOutcome::Status::kCertificateFailed;
        out.message = fmt::format("certificate failed: the plan comes within {} of a region face, less "
                                  "than --require-margin {} ({})",
                                  Metres(report.min_face_slack), Metres(flags.require_margin), report.summary);
        cert.status = "failed";
        cert.message = out.message;
      }
      stats["required_margin_m"] = flags.require_margin;
    }
  }
  out.record.certificate = cert;
  if (out.status == PlanOutcome::Status::kCertified) {
    // The planner returns unit-duration pieces: time the path.
    out.record.trajectory =
        flags.duration ? plan.trajectory.ScaledToDuration(*flags.duration)
                       : plan.trajectory.ScaledToPeakSpeed(flags.speed ? *flags.speed : kDefaultPeakSpeed);
  }
  return out;
}

}  // namespace clutterfly::cli
