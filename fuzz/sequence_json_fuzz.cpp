// sequence.json of a TUM-style sequence as `aquatof reconstruct` reads it: the directory also
// holds a fixed depth.txt naming one valid 16-bit PNG (512 x 424) and a groundtruth.txt, so only
// sequence.json varies.
#include <fstream>

#include "aquatof/core/dataset.h"
#include "fuzz_util.h"

namespace {
const std::filesystem::path& SequenceDir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d = aquatof::fuzz::WorkDir() / "sequence";
    aquatof::ImageU16 frame;
    frame.width = 512;
    frame.height = 424;
    frame.pixels.assign(512 * 424, 1000);
    aquatof::WritePng16(d / "depth" / "1.000000.png", frame);
    std::ofstream(d / "depth.txt") << "# depth maps\n1.000000 depth/1.000000.png\n";
    std::ofstream(d / "groundtruth.txt") << "# timestamp tx ty tz qx qy qz qw\n"
                                            "1.000000 0 0 0 0 0 0 1\n";
    return d;
  }();
  return dir;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path& dir = SequenceDir();
  aquatof::fuzz::WriteBytes(dir / "sequence.json", data, size);
  aquatof::fuzz::ExpectOnlyInputError([&] {
    const aquatof::Dataset dataset = aquatof::ReadDataset(dir);
    for (const aquatof::DatasetFrame& f : dataset.frames) aquatof::ReadDepthFrame(dataset, f);
  });
  return 0;
}
