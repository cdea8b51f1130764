#include "clutterfly/io/lcm_messages.h"

#include <cmath>
#include <stdexcept>

#include <lcm/lcm-cpp.hpp>

#include "clutterfly/io/atomic_file.h"

namespace clutterfly::io {

using trajectory::PiecewisePolynomial;

clutterfly_lcm::trajectory_t ToLcmTrajectory(const PiecewisePolynomial& trajectory,
                                             const std::vector<int>& piece_regions,
                                             bool certified, int64_t utime) {
  if (trajectory.empty()) {
    throw std::invalid_argument("LCM trajectory: the trajectory has no pieces, expected at least one");
  }
  if (trajectory.dim() != 3 && trajectory.dim() != 4) {
    throw std::invalid_argument("LCM trajectory: the trajectory has " +
                                std::to_string(trajectory.dim()) +
                                " outputs, expected 3 (x, y, z) or 4 (x, y, z, yaw)");
  }
  const int n = trajectory.num_pieces();
  if (!piece_regions.empty() && static_cast<int>(piece_regions.size()) != n) {
    throw std::invalid_argument("LCM trajectory: " + std::to_string(piece_regions.size()) +
                                " piece regions, expected " + std::to_string(n) + " or none");
  }
  const PiecewisePolynomial full = trajectory.WithYaw();
  clutterfly_lcm::trajectory_t m;
  m.utime = utime;
  m.frame = "world";
  m.num_pieces = n;
  m.num_coefficients = full.degree() + 1;
  m.durations = full.durations();
  m.coefficients.assign(n, std::vector<std::vector<double>>(4, std::vector<double>(m.num_coefficients)));
  m.regions.assign(n, -1);
  for (int j = 0; j < n; ++j) {
    const Eigen::MatrixXd c = full.MonomialCoefficients(j);
    for (int output = 0; output < 4; ++output) {
      for (int k = 0; k < m.num_coefficients; ++k) m.coefficients[j][output][k] = c(k, output);
    }
    if (!piece_regions.empty()) m.regions[j] = piece_regions[j];
  }
  m.certified = certified;
  return m;
}

PiecewisePolynomial FromLcmTrajectory(const clutterfly_lcm::trajectory_t& m) {
  const std::string what = "LCM trajectory_t";
  if (m.num_pieces < 1 || m.num_coefficients < 1) {
    throw std::invalid_argument(what + ": num_pieces " + std::to_string(m.num_pieces) +
                                ", num_coefficients " + std::to_string(m.num_coefficients) +
                                ", expected both >= 1");
  }
  if (static_cast<int>(m.durations.size()) != m.num_pieces ||
      static_cast<int>(m.coefficients.size()) != m.num_pieces) {
    throw std::invalid_argument(what + ": durations and coefficients must have num_pieces (" +
                                std::to_string(m.num_pieces) + ") entries");
  }
  std::vector<Eigen::MatrixXd> coefficients;
  for (int j = 0; j < m.num_pieces; ++j) {
    if (!(m.durations[j] > 0.0) || !std::isfinite(m.durations[j])) {
      throw std::invalid_argument(what + ": piece " + std::to_string(j) + " duration " +
                                  std::to_string(m.durations[j]) + ", expected positive seconds");
    }
    if (m.coefficients[j].size() != 4) {
      throw std::invalid_argument(what + ": piece " + std::to_string(j) +
                                  " expected 4 outputs (x, y, z, yaw)");
    }
    Eigen::MatrixXd c(m.num_coefficients, 4);
    for (int output = 0; output < 4; ++output) {
      if (static_cast<int>(m.coefficients[j][output].size()) != m.num_coefficients) {
        throw std::invalid_argument(what + ": piece " + std::to_string(j) + " output " +
                                    std::to_string(output) + " expected " +
                                    std::to_string(m.num_coefficients) + " coefficients");
      }
      for (int k = 0; k < m.num_coefficients; ++k) c(k, output) = m.coefficients[j][output][k];
    }
    coefficients.push_back(std::move(c));
  }
  return PiecewisePolynomial::FromMonomial(m.durations, coefficients);
}

void WriteLcmLog(const std::string& path, const std::vector<LcmLogEvent>& events) {
  for (size_t i = 0; i < events.size(); ++i) {
    if (events[i].channel.empty()) {
      throw std::invalid_argument("LCM log: event " + std::to_string(i) + " has no channel name");
    }
    if (i > 0 && events[i].utime < events[i - 1].utime) {
      throw std::invalid_argument("LCM log: event " + std::to_string(i) + " at utime " +
                                  std::to_string(events[i].utime) + " comes before event " +
                                  std::to_string(i - 1) + " at " +
                                  std::to_string(events[i - 1].utime) +
                                  ", expected non-decreasing times");
    }
  }
  WriteFileAtomicallyWith(path, [&](const std::string& temp) {
    lcm::LogFile log(temp, "w");
    if (!log.good()) throw FileError("cannot write LCM log '" + path + "'");
    for (const LcmLogEvent& e : events) {
      lcm::LogEvent event{};
      event.timestamp = e.utime;
      event.channel = e.channel;
      event.datalen = static_cast<int32_t>(e.data.size());
      event.data = const_cast<char*>(e.data.data());
      if (log.writeEvent(&event) != 0) throw FileError("cannot write LCM log '" + path + "'");
    }
    if (std::fflush(log.getFilePtr()) != 0) throw FileError("cannot write LCM log '" + path + "'");
  });
}

std::vector<LcmLogEvent> ReadLcmLog(const std::string& path) {
  lcm::LogFile log(path, "r");
  if (!log.good()) throw FileError("cannot read LCM log '" + path + "'");
  std::vector<LcmLogEvent> events;
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    events.push_back({e->timestamp, e->channel,
                      std::string(static_cast<const char*>(e->data), static_cast<size_t>(e->datalen))});
  }
  return events;
}

}  // namespace clutterfly::io
