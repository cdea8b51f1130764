#pragma once
/** @file
The fixed-rate schedule of every periodic task of a simulated flight (motion capture, control,
on-board loop, telemetry, log): a task runs at the first physics step at or after each multiple
of its period. */

namespace clutterfly::simulation {

/** Due(t) is true at the first time t (within 1e-9 s) at or after each of start, start + 1/rate,
start + 2/rate, ...; several multiples passed by one step fire once. A rate <= 0 never fires.
Call Due() with non-decreasing t. */
class Periodic {
 public:
  /** `rate_hz` in Hz, `start` in seconds. */
  explicit Periodic(double rate_hz, double start = 0.0)
      : period_(rate_hz > 0.0 ? 1.0 / rate_hz : 0.0), next_(start) {}

  /** True if the task runs at time t (seconds); advances the schedule past t. */
  bool Due(double t) {
    if (period_ <= 0.0 || t < next_ - 1e-9) return false;
    while (next_ <= t + 1e-9) next_ += period_;
    return true;
  }

 private:
  double period_;
  double next_;
};

}  // namespace clutterfly::simulation
