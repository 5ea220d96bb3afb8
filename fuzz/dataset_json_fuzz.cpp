// dataset.json as `aquatof reconstruct` / `calibrate` / `score` read a dataset directory, then the
// first frames' depth PNGs checked against it (ReadDepthFrame). The directory holds two valid
// 16-bit PNGs, depth/000000.png and depth/000001.png (512 x 424, as a render writes them), so
// the frames of the seeds exist.
#include <algorithm>

#include "aquatof/core/dataset.h"
#include "fuzz_util.h"

namespace {
const std::filesystem::path& DatasetDir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d = aquatof::fuzz::WorkDir() / "dataset";
    aquatof::ImageU16 frame;
    frame.width = 512;
    frame.height = 424;
    frame.pixels.assign(512 * 424, 1000);
    aquatof::WritePng16(d / "depth" / "000000.png", frame);
    aquatof::WritePng16(d / "depth" / "000001.png", frame);
    return d;
  }();
  return dir;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path& dir = DatasetDir();
  aquatof::fuzz::WriteBytes(dir / "dataset.json", data, size);
  aquatof::fuzz::ExpectOnlyInputError([&] {
    const aquatof::Dataset dataset = aquatof::ReadDataset(dir);
    for (std::size_t i = 0; i < std::min<std::size_t>(dataset.frames.size(), 2); ++i)
      aquatof::ReadDepthFrame(dataset, dataset.frames[i]);
  });
  return 0;
}
