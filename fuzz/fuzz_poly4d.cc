// libFuzzer target: the Crazyflie firmware's poly4d binary (io/poly4d.h).
#include "clutterfly/io/poly4d.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace clutterfly;
  const std::string bytes = fuzz::AsText(data, size);
  fuzz::ParsesOrRejects([&] { (void)io::DecodePoly4d(bytes, "fuzz.bin"); });
  return 0;
}
