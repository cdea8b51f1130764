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

namespace detail {

void CheckTrajectoryEncoding(const std::string& bytes, const std::string& what) {
  // The encoding: type hash (8 bytes), utime (8), frame as int32 length (with the terminating
  // zero) and that many bytes, num_pieces (4), num_coefficients (4), then durations
  // [num_pieces] (8 each), coefficients [num_pieces][4][num_coefficients] (8 each), regions
  // [num_pieces] (4 each), certified (1). Big-endian, read with LCM's own functions.
  const char* data = bytes.data();
  const int size = static_cast<int>(bytes.size());  // DecodeLcm checked that it fits
  int64_t hash = 0;
  if (__int64_t_decode_array(data, 0, size, &hash, 1) < 0 ||
      hash != clutterfly_lcm::trajectory_t::getHash()) {
    return;
  }
  const std::string message = what + ": " + std::to_string(bytes.size()) +
                              " bytes do not decode as trajectory_t: ";
  int32_t frame_length = 0;
  if (__int32_t_decode_array(data, 16, size - 16, &frame_length, 1) < 0) return;
  if (frame_length < 1) {
    throw std::invalid_argument(message + "frame length " + std::to_string(frame_length) +
                                ", expected at least 1 (the string's terminating zero)");
  }
  const int64_t counts_at = 20 + static_cast<int64_t>(frame_length);
  if (counts_at + 8 > size) return;
  int32_t num_pieces = 0;
  int32_t num_coefficients = 0;
  const int at = static_cast<int>(counts_at);
  (void)__int32_t_decode_array(data, at, size - at, &num_pieces, 1);
  (void)__int32_t_decode_array(data, at + 4, size - at - 4, &num_coefficients, 1);
  if (num_pieces < 0 || num_coefficients < 0) {
    throw std::invalid_argument(message + "num_pieces " + std::to_string(num_pieces) +
                                ", num_coefficients " + std::to_string(num_coefficients) +
                                ", expected both >= 0");
  }
  // Per piece: a duration, 4 x num_coefficients coefficients, a region; then the certified flag.
  const uint64_t left = static_cast<uint64_t>(size - at - 8);
  const uint64_t per_piece = 8 + 4 * 8 * static_cast<uint64_t>(num_coefficients) + 4;
  if (left < 1 || static_cast<uint64_t>(num_pieces) > (left - 1) / per_piece) {
    throw std::invalid_argument(
        message + "num_pieces " + std::to_string(num_pieces) + " with num_coefficients " +
        std::to_string(num_coefficients) + " need " + std::to_string(per_piece) +
        " bytes per piece, but " + std::to_string(left) + " bytes follow the counts");
  }
}

}  // namespace detail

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
