// libFuzzer target: the YAML environment format (environment/loaders.h), then the mission
// checks a CLI command would run next (environment/mission.h).
#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mission.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace clutterfly;
  const std::string text = fuzz::AsText(data, size);
  environment::Environment env;
  // Mesh paths resolve against a folder that does not exist, so inputs cannot reach real files
  // through relative paths.
  if (!fuzz::ParsesOrRejects([&] {
        env = environment::ParseYamlEnvironment(text, "fuzz.yaml", "/nonexistent-fuzz-dir");
      })) {
    return 0;
  }
  fuzz::ParsesOrRejects([&] { environment::ValidateEnvironment(env); });
  return 0;
}
