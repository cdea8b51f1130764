#pragma once
/** @file
Crazyswarm / crazyswarm2 trajectory CSV files (the format `uav_trajectory.py` loads with
`loadtxt(skiprows=1, usecols=range(33))` and `cf.uploadTrajectory` sends to the Crazyflie).
Layout, documented in docs/crazyswarm_csv.md: one header line, then one row per piece with 33
numbers: `duration, x^0..x^7, y^0..y^7, z^0..z^7, yaw^0..yaw^7`, the coefficients in ascending
powers of piece-local time tau in [0, duration] seconds; x, y, z in metres, yaw in radians. */

#include <string>
#include <string_view>

#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::io {

/** Numbers in a Crazyswarm row: the duration and 4 x 8 coefficients. */
inline constexpr int kCrazyswarmColumns = 33;

/** The header line this module writes (no trailing comma). */
std::string CrazyswarmHeader();

/** The file's text. Degree below 7 is raised exactly; a 3-output trajectory gets yaw 0; a
one-piece trajectory is cut into two equal halves (exactly: de Casteljau at the middle) because
Crazyswarm's loader cannot read a file with one row. Numbers are written in their shortest
round-trip form.
@throws std::invalid_argument if the trajectory is empty, has other than 3 or 4 outputs or has
degree above 7. */
std::string FormatCrazyswarmCsv(const trajectory::PiecewisePolynomial& trajectory);

/** FormatCrazyswarmCsv() written atomically to `path`.
@throws std::invalid_argument as FormatCrazyswarmCsv() (nothing is written);
@throws FileError if the file cannot be written. */
void WriteCrazyswarmCsv(const std::string& path, const trajectory::PiecewisePolynomial& trajectory);

/** Parses a Crazyswarm CSV text: the first line is a header and is skipped (it must not be a row
of numbers); blank lines and lines starting with '#' are skipped; each row needs at least 33
numbers (a trailing comma is accepted, columns beyond 33 are ignored, as Crazyswarm does).
Returns a 4-output degree-7 trajectory. `source` names the file in messages.

Only rows that FormatCrazyswarmCsv() can write back to a file that reads again are accepted: a
duration T in [1e-43, 1e42] s, and for every coefficient c of tau^k, |c| T^k at most 2^-32 of
the largest double (4.2e298) times min(1, T)^7. The conversion to Bernstein form and back
divides rounding errors by T^k, so shorter pieces allow smaller scaled coefficients. A one-row
file is written as two halves, so there T is half the row's duration (at least 1e-43 s) and the
bound on |c| T^k (with the row's duration) is halved again.
@throws std::invalid_argument naming `source`, the line, the field and what was expected
("figure8.csv line 4, field 7 (x^5): 'abc' is not a number"), or if there is no row, a
duration is not positive, or a duration or coefficient is outside the range above. */
trajectory::PiecewisePolynomial ParseCrazyswarmCsv(std::string_view text, std::string_view source);

/** Reads and parses `path`. @throws FileError if unreadable; as ParseCrazyswarmCsv(). */
trajectory::PiecewisePolynomial ReadCrazyswarmCsv(const std::string& path);

}  // namespace clutterfly::io
