#include "clutterfly/station/clock.h"

#include <chrono>
#include <thread>

namespace clutterfly::station {

int64_t SteadyClock::NowMicros() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

void SteadyClock::SleepUntil(int64_t t_us) {
  std::this_thread::sleep_until(
      std::chrono::steady_clock::time_point(std::chrono::microseconds(t_us)));
}

int64_t ManualClock::NowMicros() {
  std::lock_guard<std::mutex> lock(mutex_);
  return now_;
}

void ManualClock::SleepUntil(int64_t t_us) {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [&] { return now_ >= t_us; });
}

void ManualClock::AdvanceTo(int64_t t_us) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (t_us <= now_) return;
    now_ = t_us;
  }
  changed_.notify_all();
}

}  // namespace clutterfly::station
