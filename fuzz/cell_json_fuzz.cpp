// A finished cell's cell.json as `aquatof sweep --collect` reads it (ReadCellRecord), for the
// shipped experiment with every pipeline (e2_pool_wall_stages.yaml).
#include "aquatof/experiments/sweep.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const aquatof::Experiment experiment = aquatof::LoadExperiment(
      std::filesystem::path(AQUATOF_SOURCE_DIR) / "experiments" / "e2_pool_wall_stages.yaml", {});
  const std::filesystem::path file = aquatof::fuzz::WriteInput("cell.json", data, size);
  aquatof::fuzz::ExpectOnlyInputError([&] { aquatof::ReadCellRecord(file, experiment); });
  return 0;
}
