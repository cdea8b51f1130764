// libFuzzer target: LCM trajectory messages (io/lcm_messages.h): decode, then convert.
#include "clutterfly/io/lcm_messages.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace clutterfly;
  const std::string bytes = fuzz::AsText(data, size);
  clutterfly_lcm::trajectory_t message;
  if (!fuzz::ParsesOrRejects([&] {
        message = io::DecodeLcm<clutterfly_lcm::trajectory_t>(bytes, "fuzz.lcm");
      })) {
    return 0;
  }
  fuzz::ParsesOrRejects([&] { (void)io::FromLcmTrajectory(message); });
  return 0;
}
