// libFuzzer target: vehicle description YAML (model/vehicle_yaml.h); an accepted file must
// write back to YAML that parses to the same vehicle (the same name and numbers: VehicleToYaml
// writes every field, numbers at full precision, so equal text means equal parameters).
#include "clutterfly/model/vehicle_yaml.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace clutterfly;
  const std::string text = fuzz::AsText(data, size);
  model::VehicleParameters params;
  if (!fuzz::ParsesOrRejects([&] { params = model::ParseVehicle(text, "fuzz.yaml"); })) return 0;
  const std::string written = model::VehicleToYaml(params);
  const model::VehicleParameters back = model::ParseVehicle(written, "fuzz-roundtrip.yaml");
  fuzz::Require(back.name == params.name, "vehicle YAML round trip keeps the name");
  fuzz::Require(model::VehicleToYaml(back) == written, "vehicle YAML round trip keeps every field");
  return 0;
}
