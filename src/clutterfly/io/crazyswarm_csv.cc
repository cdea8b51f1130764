#include "clutterfly/io/crazyswarm_csv.h"

#include <stdexcept>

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
  FirmwarePieces pieces;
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
    double values[kCrazyswarmColumns];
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
    FirmwareCoefficients coefficients;
    for (int output = 0; output < 4; ++output) {
      for (int k = 0; k < kFirmwareCoefficients; ++k) {
        coefficients(k, output) = values[1 + output * kFirmwareCoefficients + k];
      }
    }
    pieces.durations.push_back(values[0]);
    pieces.coefficients.push_back(coefficients);
  }
  if (pieces.durations.empty()) {
    throw std::invalid_argument(file + ": no rows after the header line, expected one row of " +
                                std::to_string(kCrazyswarmColumns) + " numbers per piece");
  }
  return FromFirmwarePieces(pieces);
}

trajectory::PiecewisePolynomial ReadCrazyswarmCsv(const std::string& path) {
  return ParseCrazyswarmCsv(ReadFile(path), path);
}

}  // namespace clutterfly::io
