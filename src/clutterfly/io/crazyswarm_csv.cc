#include "clutterfly/io/crazyswarm_csv.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "clutterfly/io/atomic_file.h"
#include "clutterfly/io/monomial_pieces.h"
#include "clutterfly/io/text_fields.h"

namespace clutterfly::io {
namespace {

constexpr const char* kOutputs[4] = {"x", "y", "z", "yaw"};

std::string ColumnName(int column) {
  if (column == 0) return "duration";
  const int output = (column - 1) / kFirmwareCoefficients;
  const int power = (column - 1) % kFirmwareCoefficients;
  return std::string(kOutputs[output]) + "^" + std::to_string(power);
}

// What a row may hold so that the file writes back to one that reads again. The reader keeps a
// piece as Bernstein control points (coefficient a_k times duration^k, then sums of 8 terms) and
// the writer converts back (sums with binomial weights up to 672, then over duration^k), where
// rounding errors of the largest scaled coefficient are divided by duration^k. So every
// |a_k| T^k must stay below kLargestScaled times min(1, T)^7, with T the duration the piece is
// written with, and T^7 must be a normal double. A one-row file is written as two halves
// (duration T / 2), and the second half's scaled coefficients reach up to twice the row's, so
// its bound is halved. The conditions depend on T and on the scaled coefficients, which a write
// changes only by rounding, so a file written from an accepted one is accepted again.
constexpr double kLargestScaled = std::numeric_limits<double>::max() / 4294967296.0;  // 2^-32
constexpr double kShortestDuration = 1e-43;  // ^7 = 1e-301, a normal double
constexpr double kLongestDuration = 1e42;    // ^7 = 1e294 < kLargestScaled

struct Row {
  std::string where;  // "file line N"
  double values[kCrazyswarmColumns];
};

// Throws std::invalid_argument naming the row and the column if `row` would not write back.
void CheckWritesBack(const Row& row, bool written_in_halves) {
  const double duration = row.values[0];
  const double written = written_in_halves ? 0.5 * duration : duration;
  if (!(written >= kShortestDuration && duration <= kLongestDuration)) {
    const double shortest = written_in_halves ? 2 * kShortestDuration : kShortestDuration;
    throw std::invalid_argument(
        row.where + ", field 1 (duration): " + FormatDouble(duration) +
        " s, expected a duration in [" + FormatDouble(shortest) + ", " +
        FormatDouble(kLongestDuration) +
        "] s, so that the coefficients convert and write back" +
        (written_in_halves ? " (a one-row file is written as two halves)" : ""));
  }
  double shrink = 1.0;  // min(1, written)^7
  for (int k = 0; k < kFirmwareCoefficients - 1; ++k) shrink *= std::min(1.0, written);
  const double limit = kLargestScaled * shrink * (written_in_halves ? 0.5 : 1.0);
  for (int c = 1; c < kCrazyswarmColumns; ++c) {
    const int power = (c - 1) % kFirmwareCoefficients;
    double scaled = std::abs(row.values[c]);
    for (int k = 0; k < power; ++k) scaled *= duration;
    if (!(scaled <= limit)) {
      throw std::invalid_argument(
          row.where + ", field " + std::to_string(c + 1) + " (" + ColumnName(c) + "): " +
          FormatDouble(row.values[c]) + " is too large to write back for a " +
          FormatDouble(duration) + " s piece" +
          (written_in_halves ? " written as two halves" : "") + ": |" + ColumnName(c) +
          "| x duration^" + std::to_string(power) + " must be at most " + FormatDouble(limit));
    }
  }
}

}  // namespace

std::string CrazyswarmHeader() {
  std::string header;
  for (int c = 0; c < kCrazyswarmColumns; ++c) {
    if (c > 0) header += ',';
    header += ColumnName(c);
  }
  return header;
}

std::string FormatCrazyswarmCsv(const trajectory::PiecewisePolynomial& trajectory) {
  // Validate (degree, outputs) before splitting so the messages speak of the caller's trajectory.
  FirmwarePieces pieces = ToFirmwarePieces(trajectory, "Crazyswarm CSV");
  if (trajectory.num_pieces() == 1) {
    pieces = ToFirmwarePieces(SplitPiecesInHalf(trajectory), "Crazyswarm CSV");
  }
  std::string text = CrazyswarmHeader();
  text += '\n';
  for (size_t j = 0; j < pieces.durations.size(); ++j) {
    text += FormatDouble(pieces.durations[j]);
    for (int output = 0; output < 4; ++output) {
      for (int k = 0; k < kFirmwareCoefficients; ++k) {
        text += ',';
        text += FormatDouble(pieces.coefficients[j](k, output));
      }
    }
    text += '\n';
  }
  return text;
}

void WriteCrazyswarmCsv(const std::string& path, const trajectory::PiecewisePolynomial& trajectory) {
  WriteFileAtomically(path, FormatCrazyswarmCsv(trajectory));
}

trajectory::PiecewisePolynomial ParseCrazyswarmCsv(std::string_view text, std::string_view source) {
  const std::string file(source);
  const std::vector<std::string_view> lines = SplitLines(text);
  if (lines.empty()) {
    throw std::invalid_argument(file + ": the file is empty, expected a header line and rows of " +
                                std::to_string(kCrazyswarmColumns) + " numbers");
  }
  {
    const auto header = SplitCsvFields(lines[0]);
    double ignored = 0.0;
    if (!header.empty() && ParseFiniteDouble(header[0], &ignored)) {
      throw std::invalid_argument(
          file + " line 1: expected a header line (e.g. 'duration,x^0,...,yaw^7'), got a row of "
                 "numbers (Crazyswarm skips the first line, so this piece would be lost)");
    }
  }
  std::vector<Row> rows;
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::string_view line = Trim(lines[i]);
    if (line.empty() || line.front() == '#') continue;
    const std::string where = file + " line " + std::to_string(i + 1);
    const auto fields = SplitCsvFields(line);
    if (static_cast<int>(fields.size()) < kCrazyswarmColumns) {
      throw std::invalid_argument(where + ": expected " + std::to_string(kCrazyswarmColumns) +
                                  " numbers (duration, x^0..x^7, y^0..y^7, z^0..z^7, "
                                  "yaw^0..yaw^7), got " + std::to_string(fields.size()) +
                                  " fields");
    }
    Row& row = rows.emplace_back();
    row.where = where;
    double* values = row.values;
    for (int c = 0; c < kCrazyswarmColumns; ++c) {
      if (!ParseFiniteDouble(fields[c], &values[c])) {
        throw std::invalid_argument(where + ", field " + std::to_string(c + 1) + " (" +
                                    ColumnName(c) + "): '" + std::string(fields[c]) +
                                    "' is not a finite number");
      }
    }
    if (!(values[0] > 0.0)) {
      throw std::invalid_argument(where + ", field 1 (duration): " + FormatDouble(values[0]) +
                                  " s, expected a positive duration in seconds");
    }
  }
  if (rows.empty()) {
    throw std::invalid_argument(file + ": no rows after the header line, expected one row of " +
                                std::to_string(kCrazyswarmColumns) + " numbers per piece");
  }
  FirmwarePieces pieces;
  for (const Row& row : rows) {
    CheckWritesBack(row, rows.size() == 1);
    FirmwareCoefficients coefficients;
    for (int output = 0; output < 4; ++output) {
      for (int k = 0; k < kFirmwareCoefficients; ++k) {
        coefficients(k, output) = row.values[1 + output * kFirmwareCoefficients + k];
      }
    }
    pieces.durations.push_back(row.values[0]);
    pieces.coefficients.push_back(coefficients);
  }
  return FromFirmwarePieces(pieces);
}

trajectory::PiecewisePolynomial ReadCrazyswarmCsv(const std::string& path) {
  return ParseCrazyswarmCsv(ReadFile(path), path);
}

}  // namespace clutterfly::io
