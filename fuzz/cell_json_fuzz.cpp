// A finished cell's cell.json as `aquatof sweep --collect` reads it (ReadCellRecord), for the
// shipped smoke experiment (its pipeline exact; the seed is one of its cells).
#include "aquatof/experiments/sweep.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const aquatof::Experiment experiment = aquatof::LoadExperiment(
      std::filesystem::path(AQUATOF_SOURCE_DIR) / "experiments" / "smoke.yaml", {});
  const std::filesystem::path file = aquatof::fuzz::WriteInput("cell.json", data, size);
  aquatof::fuzz::ExpectOnlyInputError([&] { aquatof::ReadCellRecord(file, experiment); });
  return 0;
}
