#pragma once
/** @file
Internal to the environment loaders. urdfdom (and libsdformat, which runs urdfdom on files that
may be URDF) report problems through console_bridge, which prints by default and whose output
handler is process-wide. While a loader parses, a ConsoleCapture collects the messages instead,
under one lock shared by every loader (so parses in two threads do not swap handlers). */

#include <mutex>
#include <string>

#include <console_bridge/console.h>

namespace clutterfly::environment::internal {

/** The lock every console_bridge capture holds. */
inline std::mutex& ConsoleBridgeMutex() {
  static std::mutex mutex;
  return mutex;
}

/** Collects console_bridge messages of error level or above. Installed on construction,
restored on destruction; hold ConsoleBridgeMutex() for its life. */
class ConsoleCapture : public console_bridge::OutputHandler {
 public:
  ConsoleCapture() { console_bridge::useOutputHandler(this); }
  ~ConsoleCapture() override { console_bridge::restorePreviousOutputHandler(); }
  ConsoleCapture(const ConsoleCapture&) = delete;
  ConsoleCapture& operator=(const ConsoleCapture&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/,
           int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      errors_ += (errors_.empty() ? "" : "; ") + text;
    }
  }
  /** Error-level messages ("; "-separated). */
  const std::string& errors() const { return errors_; }

 private:
  std::string errors_;
};

}  // namespace clutterfly::environment::internal
