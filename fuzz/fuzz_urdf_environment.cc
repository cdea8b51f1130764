// libFuzzer target: URDF environments through urdfdom (environment/loaders.h), then the mission
// checks (environment/mission.h).
#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mission.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace clutterfly;
  const std::string text = fuzz::AsText(data, size);
  environment::Environment env;
  if (!fuzz::ParsesOrRejects([&] {
        env = environment::ParseUrdfEnvironment(text, "fuzz.urdf", "/nonexistent-fuzz-dir");
      })) {
    return 0;
  }
  fuzz::ParsesOrRejects([&] { environment::ValidateEnvironment(env); });
  return 0;
}
