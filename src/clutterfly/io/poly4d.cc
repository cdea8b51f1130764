#include "clutterfly/io/poly4d.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "clutterfly/io/atomic_file.h"
#include "clutterfly/io/monomial_pieces.h"
#include "clutterfly/io/text_fields.h"

namespace clutterfly::io {
namespace {

static_assert(sizeof(float) == 4 && std::numeric_limits<float>::is_iec559,
              "poly4d needs IEEE-754 binary32 floats");

void AppendFloatLE(std::string* out, float value) {
  uint32_t bits = 0;
  std::memcpy(&bits, &value, 4);
  for (int b = 0; b < 4; ++b) out->push_back(static_cast<char>((bits >> (8 * b)) & 0xFFu));
}

float ReadFloatLE(const char* data) {
  uint32_t bits = 0;
  for (int b = 0; b < 4; ++b) bits |= static_cast<uint32_t>(static_cast<unsigned char>(data[b])) << (8 * b);
  float value = 0.0f;
  std::memcpy(&value, &bits, 4);
  return value;
}

float ToFloat32(double value, int piece, const char* what) {
  const float f = static_cast<float>(value);
  if (!std::isfinite(f)) {
    throw std::invalid_argument("poly4d: piece " + std::to_string(piece) + " " + what + " " +
                                FormatDouble(value) + " does not fit in a float32");
  }
  return f;
}

}  // namespace

std::string EncodePoly4d(const trajectory::PiecewisePolynomial& trajectory,
                         const Poly4dOptions& options) {
  if (options.max_pieces < 1) {
    throw std::invalid_argument("Poly4dOptions::max_pieces is " + std::to_string(options.max_pieces) +
                                ", expected at least 1");
  }
  const FirmwarePieces pieces = ToFirmwarePieces(trajectory, "poly4d");
  const int n = static_cast<int>(pieces.durations.size());
  if (n > options.max_pieces) {
    throw std::invalid_argument(
        "poly4d: the trajectory has " + std::to_string(n) + " pieces, but the Crazyflie's " +
        "trajectory memory holds at most " + std::to_string(options.max_pieces) +
        " (4096 bytes, 132 bytes a piece); split it into parts of at most " +
        std::to_string(options.max_pieces) +
        " pieces (clutterfly export --poly4d-split) and upload them one after another");
  }
  std::string bytes;
  bytes.reserve(static_cast<size_t>(n) * kPoly4dBytes);
  for (int j = 0; j < n; ++j) {
    for (int output = 0; output < 4; ++output) {
      for (int k = 0; k < kFirmwareCoefficients; ++k) {
        AppendFloatLE(&bytes, ToFloat32(pieces.coefficients[j](k, output), j, "coefficient"));
      }
    }
    AppendFloatLE(&bytes, ToFloat32(pieces.durations[j], j, "duration"));
  }
  return bytes;
}

void WritePoly4d(const std::string& path, const trajectory::PiecewisePolynomial& trajectory,
                 const Poly4dOptions& options) {
  WriteFileAtomically(path, EncodePoly4d(trajectory, options));
}

trajectory::PiecewisePolynomial DecodePoly4d(std::string_view bytes, std::string_view source) {
  const std::string file(source);
  if (bytes.empty() || bytes.size() % kPoly4dBytes != 0) {
    throw std::invalid_argument(file + ": " + std::to_string(bytes.size()) +
                                " bytes, expected a positive multiple of " +
                                std::to_string(kPoly4dBytes) + " (one poly4d piece)");
  }
  const int n = static_cast<int>(bytes.size() / kPoly4dBytes);
  FirmwarePieces pieces;
  for (int j = 0; j < n; ++j) {
    const char* base = bytes.data() + static_cast<size_t>(j) * kPoly4dBytes;
    FirmwareCoefficients c;
    for (int output = 0; output < 4; ++output) {
      for (int k = 0; k < kFirmwareCoefficients; ++k) {
        const int offset = 4 * (output * kFirmwareCoefficients + k);
        const float value = ReadFloatLE(base + offset);
        if (!std::isfinite(value)) {
          throw std::invalid_argument(file + ": piece " + std::to_string(j) + ", byte " +
                                      std::to_string(j * kPoly4dBytes + offset) +
                                      ": coefficient is not finite");
        }
        c(k, output) = value;
      }
    }
    const float duration = ReadFloatLE(base + 128);
    if (!(std::isfinite(duration) && duration > 0.0f)) {
      throw std::invalid_argument(file + ": piece " + std::to_string(j) + ", byte " +
                                  std::to_string(j * kPoly4dBytes + 128) + ": duration " +
                                  FormatDouble(duration) + ", expected a positive number of seconds");
    }
    pieces.durations.push_back(duration);
    pieces.coefficients.push_back(c);
  }
  return FromFirmwarePieces(pieces);
}

trajectory::PiecewisePolynomial ReadPoly4d(const std::string& path) {
  return DecodePoly4d(ReadFile(path), path);
}

std::vector<std::pair<std::string, std::string>> EncodePoly4dParts(
    const trajectory::PiecewisePolynomial& trajectory, const std::string& path,
    const Poly4dOptions& options) {
  std::vector<std::pair<std::string, std::string>> files;
  if (trajectory.num_pieces() <= options.max_pieces) {
    files.emplace_back(path, EncodePoly4d(trajectory, options));
    return files;
  }
  const std::filesystem::path p(path);
  int part = 1;
  for (int first = 0; first < trajectory.num_pieces(); first += options.max_pieces, ++part) {
    const int count = std::min(options.max_pieces, trajectory.num_pieces() - first);
    const std::filesystem::path name =
        p.parent_path() / (p.stem().string() + ".part" + std::to_string(part) + p.extension().string());
    files.emplace_back(name.string(), EncodePoly4d(SlicePieces(trajectory, first, count), options));
  }
  return files;
}

}  // namespace clutterfly::io
