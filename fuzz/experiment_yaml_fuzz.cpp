// An experiment file as `aquatof sweep` reads it before it runs a cell: LoadExperiment, then for
// its first cells the overrides, seed and calibration distance and the cell's scene with those
// overrides (what RunCell loads first). The file sits in <work>/experiments/ with the source
// tree's scenes/ and experiments/scenes/ linked beside it, so the shipped experiments' relative
// scene paths resolve.
#include <algorithm>

#include "aquatof/experiments/sweep.h"
#include "aquatof/sim/scene.h"
#include "fuzz_util.h"

namespace {
std::filesystem::path ExperimentFile() {
  static const std::filesystem::path file = [] {
    const std::filesystem::path source(AQUATOF_SOURCE_DIR);
    const std::filesystem::path root = aquatof::fuzz::WorkDir() / "tree";
    std::filesystem::create_directories(root / "experiments");
    std::filesystem::create_directory_symlink(source / "scenes", root / "scenes");
    std::filesystem::create_directory_symlink(source / "experiments" / "scenes",
                                              root / "experiments" / "scenes");
    return root / "experiments" / "fuzz.yaml";
  }();
  return file;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path file = ExperimentFile();
  aquatof::fuzz::WriteBytes(file, data, size);
  aquatof::fuzz::ExpectOnlyInputError([&] {
    const aquatof::Experiment e = aquatof::LoadExperiment(file, {});
    for (std::size_t i = 0; i < std::min<std::size_t>(e.num_cells(), 3); ++i) {
      e.CellParameters(i);
      e.CellSeed(i);
      e.CellCalibrationDistance(i);
      e.CellReconOverrides(i);
      aquatof::LoadScene(e.scene, e.CellOverrides(i));
    }
  });
  return 0;
}
