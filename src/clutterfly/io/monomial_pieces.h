#pragma once
/** @file
The piece layout shared by the Crazyflie formats (Crazyswarm CSV, the firmware's poly4d, the LCM
trajectory message): per piece a duration and, for x, y, z and yaw, the 8 coefficients of a
degree-7 polynomial in ascending powers of piece-local time in seconds. */

#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::io {

/** Coefficients per output in the firmware's layout. */
inline constexpr int kFirmwareCoefficients = 8;

/** Row k, column c: coefficient of tau^k (tau in [0, duration] seconds) of output c (x, y, z in
metres, yaw in radians). */
using FirmwareCoefficients = Eigen::Matrix<double, kFirmwareCoefficients, 4>;

/** Durations (seconds) and coefficients of every piece. */
struct FirmwarePieces {
  std::vector<double> durations;
  std::vector<FirmwareCoefficients> coefficients;
};

/** The trajectory in the firmware layout: degree raised exactly to 7 when it is lower (the
higher powers get zero coefficients), a zero yaw added when it has 3 outputs.
@param format named in error messages ("Crazyswarm CSV", "poly4d").
@throws std::invalid_argument if the trajectory is empty, has other than 3 or 4 outputs, or has
degree above 7 (the message says the format holds at most 8 coefficients per output). */
FirmwarePieces ToFirmwarePieces(const trajectory::PiecewisePolynomial& trajectory,
                                std::string_view format);

/** The firmware layout back as a 4-output, degree-7 trajectory.
@throws std::invalid_argument as PiecewisePolynomial's constructor. */
trajectory::PiecewisePolynomial FromFirmwarePieces(const FirmwarePieces& pieces);

/** Every piece cut at its middle (de Casteljau at s = 1/2, exact up to rounding): twice the
pieces, the same function of time. */
trajectory::PiecewisePolynomial SplitPiecesInHalf(const trajectory::PiecewisePolynomial& trajectory);

/** Pieces [first, first + count) as a trajectory of their own (local time restarts at 0).
@throws std::invalid_argument if the range is empty or outside the trajectory. */
trajectory::PiecewisePolynomial SlicePieces(const trajectory::PiecewisePolynomial& trajectory,
                                            int first, int count);

}  // namespace clutterfly::io
