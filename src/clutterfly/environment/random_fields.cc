#include "clutterfly/environment/random_fields.h"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "clutterfly/environment/text.h"

namespace clutterfly::environment {
namespace {

template <typename Options>
void CheckCommon(const Options& o, const char* what, int count, const char* count_name) {
  auto fail = [&](const std::string& field, const std::string& value, const char* expected) {
    throw std::invalid_argument(std::string(what) + ": options." + field + " is " + value +
                                "; expected " + expected);
  };
  if (count < 0) fail(count_name, std::to_string(count), ">= 0");
  if (!o.region.min().allFinite() || !o.region.max().allFinite() ||
      !(o.region.min().array() < o.region.max().array()).all()) {
    fail("region", FormatVector(o.region.min()) + " .. " + FormatVector(o.region.max()),
         "a finite box with min < max");
  }
  if (!(o.min_radius > 0.0) || !std::isfinite(o.min_radius)) {
    fail("min_radius", FormatNumber(o.min_radius), "a finite value > 0");
  }
  if (!(o.max_radius >= o.min_radius) || !std::isfinite(o.max_radius)) {
    fail("max_radius", FormatNumber(o.max_radius), "a finite value >= min_radius");
  }
  if (!(o.vehicle_radius > 0.0) || !std::isfinite(o.vehicle_radius)) {
    fail("vehicle_radius", FormatNumber(o.vehicle_radius), "a finite value > 0");
  }
  if (!(o.approach_length > 0.0) || !std::isfinite(o.approach_length)) {
    fail("approach_length", FormatNumber(o.approach_length), "a finite value > 0");
  }
  if (o.sides < 3) fail("sides", std::to_string(o.sides), ">= 3");
}

template <typename Options>
Environment MissionAround(const Options& o, const std::string& name) {
  Environment env;
  env.name = name;
  env.vehicle_radius = o.vehicle_radius;
  Eigen::Vector3d lo = o.region.min();
  Eigen::Vector3d hi = o.region.max();
  lo.x() -= o.approach_length;
  hi.x() += o.approach_length;
  env.bounds = Eigen::AlignedBox3d(lo, hi);
  const Eigen::Vector3d c = o.region.center();
  env.start = Eigen::Vector3d(lo.x() + 0.5 * o.approach_length, c.y(), c.z());
  env.goal = Eigen::Vector3d(hi.x() - 0.5 * o.approach_length, c.y(), c.z());
  return env;
}

}  // namespace

Environment GenerateRandomForest(const RandomForestOptions& o) {
  CheckCommon(o, "GenerateRandomForest", o.num_poles, "num_poles");
  Environment env = MissionAround(
      o, "random forest (" + std::to_string(o.num_poles) + " poles, seed " + std::to_string(o.seed) + ")");
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Eigen::Vector3d lo = o.region.min();
  const Eigen::Vector3d size = o.region.sizes();
  env.obstacles.reserve(static_cast<std::size_t>(o.num_poles));
  for (int i = 0; i < o.num_poles; ++i) {
    const double radius = o.min_radius + (o.max_radius - o.min_radius) * unit(rng);
    // Keep the whole prism inside the region's x-y footprint.
    const double margin = radius / std::cos(M_PI / o.sides);
    const double x = lo.x() + margin + std::max(0.0, size.x() - 2 * margin) * unit(rng);
    const double y = lo.y() + margin + std::max(0.0, size.y() - 2 * margin) * unit(rng);
    env.obstacles.push_back(MakeCylinder("pole_" + std::to_string(i), Eigen::Vector3d(x, y, lo.z()),
                                         Eigen::Vector3d(x, y, o.region.max().z()), radius, o.sides));
  }
  return env;
}

Environment GenerateRandomStringField(const RandomStringFieldOptions& o) {
  CheckCommon(o, "GenerateRandomStringField", o.num_strings, "num_strings");
  Environment env = MissionAround(o, "random string field (" + std::to_string(o.num_strings) +
                                         " strings, seed " + std::to_string(o.seed) + ")");
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Vector3d lo = o.region.min();
  const Eigen::Vector3d hi = o.region.max();
  env.obstacles.reserve(static_cast<std::size_t>(o.num_strings));
  for (int i = 0; i < o.num_strings; ++i) {
    const double radius = o.min_radius + (o.max_radius - o.min_radius) * unit(rng);
    const Eigen::Vector3d p = lo + o.region.sizes().cwiseProduct(
                                       Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
    Eigen::Vector3d d(normal(rng), normal(rng), normal(rng));
    if (d.norm() < 1e-9) d = Eigen::Vector3d::UnitX();
    d.normalize();
    // Clip the line p + t d to the region (slab method): t in [t0, t1].
    double t0 = -std::numeric_limits<double>::infinity();
    double t1 = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) {
      if (std::abs(d[k]) < 1e-12) continue;
      const double a = (lo[k] - p[k]) / d[k];
      const double b = (hi[k] - p[k]) / d[k];
      t0 = std::max(t0, std::min(a, b));
      t1 = std::min(t1, std::max(a, b));
    }
    env.obstacles.push_back(MakeCylinder("string_" + std::to_string(i), p + t0 * d, p + t1 * d,
                                         radius, o.sides));
  }
  return env;
}

}  // namespace clutterfly::environment
