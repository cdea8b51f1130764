// libFuzzer target: vehicle description YAML (model/vehicle_yaml.h); an accepted file must
// write back to YAML that parses.
#include "clutterfly/model/vehicle_yaml.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace clutterfly;
  const std::string text = fuzz::AsText(data, size);
  model::VehicleParameters params;
  if (!fuzz::ParsesOrRejects([&] { params = model::ParseVehicle(text, "fuzz.yaml"); })) return 0;
  (void)model::ParseVehicle(model::VehicleToYaml(params), "fuzz-roundtrip.yaml");
  return 0;
}
