// libFuzzer target: SDFormat environments through libsdformat (environment/loaders.h), then the
// mission checks (environment/mission.h). libsdformat itself is not instrumented: coverage
// guides the fuzzer through our reading of what it returns (poses, geometry, errors, URIs).
#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mission.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace clutterfly;
  const std::string text = fuzz::AsText(data, size);
  environment::Environment env;
  if (!fuzz::ParsesOrRejects([&] {
        env = environment::ParseSdfEnvironment(text, "fuzz.sdf", "/nonexistent-fuzz-dir");
      })) {
    return 0;
  }
  fuzz::ParsesOrRejects([&] { environment::ValidateEnvironment(env); });
  return 0;
}
