// libFuzzer target: sampled time-series CSV (io/sampled_csv.h).
#include "clutterfly/io/sampled_csv.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace clutterfly;
  const std::string text = fuzz::AsText(data, size);
  fuzz::ParsesOrRejects([&] { (void)io::ParseTimeSeriesCsv(text, "fuzz.csv"); });
  return 0;
}
