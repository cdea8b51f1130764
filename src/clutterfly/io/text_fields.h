#pragma once
/** @file
Small helpers shared by the text readers and writers of this module. */

#include <string>
#include <string_view>
#include <vector>

namespace clutterfly::io {

/** Shortest text that reads back to exactly `value` (round trip), e.g. "0.1", "1e-07". */
std::string FormatDouble(double value);

/** The lines of `text`, without their line ends ("\n" or "\r\n"). */
std::vector<std::string_view> SplitLines(std::string_view text);

/** Comma-separated fields of one line, surrounding blanks trimmed. A single empty field after a
trailing comma (as in Crazyswarm's files) is dropped. */
std::vector<std::string_view> SplitCsvFields(std::string_view line);

/** `field` as a finite double, or false if it is not one number in full (no trailing text). */
bool ParseFiniteDouble(std::string_view field, double* value);

/** `text` with surrounding blanks removed. */
std::string_view Trim(std::string_view text);

}  // namespace clutterfly::io
