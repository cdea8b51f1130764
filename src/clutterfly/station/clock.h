#pragma once
/** @file
Time for the base station and the simulated vehicle: an interface so that the same loops run on
the machine's monotonic clock or on a clock a test advances by hand. */

#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace clutterfly::station {

/** A monotonic clock in microseconds. */
class Clock {
 public:
  virtual ~Clock() = default;
  /** Current time, microseconds (monotonic). */
  virtual int64_t NowMicros() = 0;
  /** Blocks until NowMicros() >= t_us (returns at once if already past). */
  virtual void SleepUntil(int64_t t_us) = 0;
};

/** std::chrono::steady_clock (CLOCK_MONOTONIC on Linux, shared by all processes of a machine,
so a station and a simulated vehicle in two processes agree on message times). */
class SteadyClock final : public Clock {
 public:
  int64_t NowMicros() override;
  void SleepUntil(int64_t t_us) override;
};

/** A clock that only moves when told to (thread-safe): SleepUntil() blocks until another
thread advances the time far enough. */
class ManualClock final : public Clock {
 public:
  explicit ManualClock(int64_t start_us = 0) : now_(start_us) {}
  int64_t NowMicros() override;
  void SleepUntil(int64_t t_us) override;
  /** Sets the time (never backwards: an earlier time is ignored) and wakes sleepers. */
  void AdvanceTo(int64_t t_us);

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  int64_t now_;
};

}  // namespace clutterfly::station
