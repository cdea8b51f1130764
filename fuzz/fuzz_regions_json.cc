// libFuzzer target: region set files (regions/region_set_io.h). An accepted file must write
// back to JSON that loads to the same number of regions.
#include "clutterfly/regions/region_set_io.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace clutterfly;
  const std::string text = fuzz::AsText(data, size);
  regions::RegionSet set;
  if (!fuzz::ParsesOrRejects([&] { set = regions::RegionSetFromJson(text, "fuzz.json"); })) {
    return 0;
  }
  const regions::RegionSet back =
      regions::RegionSetFromJson(regions::RegionSetToJson(set), "fuzz-roundtrip.json");
  fuzz::Require(back.size() == set.size(), "region set JSON round trip keeps the regions");
  return 0;
}
