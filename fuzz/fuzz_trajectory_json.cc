// libFuzzer target: trajectory JSON files (io/trajectory_json.h). An accepted file must format
// back to text that parses to the same pieces.
#include "clutterfly/io/trajectory_json.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace clutterfly;
  const std::string text = fuzz::AsText(data, size);
  io::TrajectoryRecord record;
  if (!fuzz::ParsesOrRejects([&] { record = io::ParseTrajectoryJson(text, "fuzz.json"); })) {
    return 0;
  }
  const std::string again = io::FormatTrajectoryJson(record);
  const io::TrajectoryRecord back = io::ParseTrajectoryJson(again, "fuzz-roundtrip.json");
  fuzz::Require(back.trajectory.num_pieces() == record.trajectory.num_pieces(),
                "trajectory JSON round trip keeps the piece count");
  fuzz::Require(back.trajectory.all_control_points() == record.trajectory.all_control_points(),
                "trajectory JSON round trip keeps the control points exactly");
  fuzz::Require(back.trajectory.durations() == record.trajectory.durations(),
                "trajectory JSON round trip keeps the durations exactly");
  return 0;
}
