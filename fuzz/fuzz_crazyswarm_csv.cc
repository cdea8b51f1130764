// libFuzzer target: Crazyswarm trajectory CSV (io/crazyswarm_csv.h). An accepted file must
// format back and parse again, and so must that file (the parser's bounds on what it accepts are
// meant to hold for what the writer writes from an accepted file).
#include "clutterfly/io/crazyswarm_csv.h"
#include <algorithm>

#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace clutterfly;
  const std::string text = fuzz::AsText(data, size);
  trajectory::PiecewisePolynomial traj;
  if (!fuzz::ParsesOrRejects([&] { traj = io::ParseCrazyswarmCsv(text, "fuzz.csv"); })) return 0;
  const trajectory::PiecewisePolynomial back =
      io::ParseCrazyswarmCsv(io::FormatCrazyswarmCsv(traj), "fuzz-roundtrip.csv");
  // A one-row file is written as two halves (Crazyswarm cannot load one row).
  fuzz::Require(back.num_pieces() == std::max(2, traj.num_pieces()),
                "Crazyswarm CSV round trip keeps the pieces");
  const trajectory::PiecewisePolynomial again =
      io::ParseCrazyswarmCsv(io::FormatCrazyswarmCsv(back), "fuzz-roundtrip2.csv");
  fuzz::Require(again.num_pieces() == back.num_pieces(),
                "Crazyswarm CSV second round trip keeps the pieces");
  return 0;
}
