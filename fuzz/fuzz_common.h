#pragma once
// Shared by the libFuzzer targets: every parser documents std::invalid_argument as its only
// error for bad input. Anything else that escapes (another exception type, a crash, an
// AddressSanitizer or UndefinedBehaviorSanitizer report, a hang) is a finding.

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace clutterfly::fuzz {

inline std::string AsText(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

/** Runs `parse`; a documented std::invalid_argument is the expected outcome for bad input. */
template <typename F>
bool ParsesOrRejects(F&& parse) {
  try {
    parse();
    return true;
  } catch (const std::invalid_argument&) {
    return false;
  }
}

/** A property that must hold for every accepted input (round trips): abort with a message. */
inline void Require(bool condition, const char* what) {
  if (!condition) {
    std::fprintf(stderr, "fuzz property violated: %s\n", what);
    std::abort();
  }
}

}  // namespace clutterfly::fuzz
