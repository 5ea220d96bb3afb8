// The Python tools on frames rendered by the binary: the reader of the ground-truth EXR files
// (python/aquatof_io.py) against the C++ one (core/image_io.h's ReadExr), and the frame preview
// (plots/frame_preview.py).
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "aquatof/core/image_io.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

namespace fs = std::filesystem;

// Oracle: ReadExr's channels, names, order and every float's bits, on a frame rendered with --raw;
// the Python side (tests/python/dump_frame.py) also checks the channel names, shapes and dtype
// README.md documents.
TEST(PythonReader, ReadsEveryChannelAsTheCppReaderDoes) {
  testing::TempDir dir;
  const fs::path scene = dir.path() / "scene.yaml";
  testing::WriteText(scene, testing::kWallScene);
  const fs::path dataset = dir.path() / "dataset";
  const testing::CommandResult render =
      testing::RunAquatof("render '" + scene.string() + "' --out '" + dataset.string() +
                              "' --frames 1 --raw --threads 2",
                          dir.path() / "logs");
  ASSERT_EQ(render.exit_code, 0) << render.err;

  const fs::path dump = dir.path() / "dump";
  const testing::CommandResult python = testing::RunCommand(
      "/usr/bin/python3 '" + std::string(AQUATOF_SOURCE_DIR) + "/tests/python/dump_frame.py' '" +
          AQUATOF_SOURCE_DIR + "' '" + dataset.string() + "' 0 '" + dump.string() + "'",
      dir.path() / "logs");
  ASSERT_EQ(python.exit_code, 0) << python.err;

  for (const char* kind : {"exr", "raw"}) {
    const ExrImage expected = ReadExr(dataset / kind / "000000.exr");
    const std::vector<std::string> order =
        testing::Lines(testing::ReadText(dump / kind / "order.txt"));
    ASSERT_EQ(order.size(), expected.channels.size()) << kind;
    for (std::size_t c = 0; c < order.size(); ++c) {
      const ExrChannel& channel = expected.channels[c];
      EXPECT_EQ(order[c], channel.name) << kind << " channel " << c;
      const std::string bytes = testing::ReadText(dump / kind / (channel.name + ".f32"));
      ASSERT_EQ(bytes.size(), channel.pixels.size() * sizeof(float)) << kind << "/" << channel.name;
      EXPECT_EQ(std::memcmp(bytes.data(), channel.pixels.data(), bytes.size()), 0)
          << kind << "/" << channel.name << ": Python read other values than ReadExr";
    }
  }
}

// Oracle: in the turbid pool (marine snow) a few particle returns near the port are hundreds of
// times brighter than the wall, which fills most of the frame. Scaled by percentiles the wall's
// median IR lands well inside the 8-bit preview's range (scaled by the maximum it would be ~1 of
// 255), and the preview has the frame's size.
TEST(FramePreview, IrPreviewIsNotWashedOutByParticles) {
  testing::TempDir dir;
  const fs::path dataset = dir.path() / "turbid";
  const testing::CommandResult render = testing::RunAquatof(
      "render '" + std::string(AQUATOF_SOURCE_DIR) + "/scenes/turbid_pool.yaml' --out '" +
          dataset.string() + "' --frames 1 --threads 2",
      dir.path() / "logs");
  ASSERT_EQ(render.exit_code, 0) << render.err;
  const fs::path figure = dir.path() / "preview.png", ir8 = dir.path() / "ir8.png";
  const testing::CommandResult preview = testing::RunCommand(
      "/usr/bin/python3 '" + std::string(AQUATOF_SOURCE_DIR) + "/plots/frame_preview.py' '" +
          dataset.string() + "' 0 --out '" + figure.string() + "' --ir8 '" + ir8.string() + "'",
      dir.path() / "logs");
  ASSERT_EQ(preview.exit_code, 0) << preview.err;
  EXPECT_GT(fs::file_size(figure), 10000u);
  const testing::CommandResult check = testing::RunCommand(
      "/usr/bin/python3 -c \"import numpy as np, PIL.Image as I, json; "
      "raw = np.array(I.open('" +
          (dataset / "ir" / "000000.png").string() +
          "')); "
          "p = np.array(I.open('" +
          ir8.string() +
          "')); "
          "print(p.dtype, p.shape[1], p.shape[0], int(np.median(p)), int(raw.max()) > 100 * "
          "int(np.median(raw)))\"",
      dir.path() / "logs");
  ASSERT_EQ(check.exit_code, 0) << check.err;
  std::istringstream fields(check.out);
  std::string dtype, brighter;
  int width = 0, height = 0, median = 0;
  fields >> dtype >> width >> height >> median >> brighter;
  EXPECT_EQ(dtype, "uint8");
  EXPECT_EQ(width, 512);
  EXPECT_EQ(height, 424);
  EXPECT_EQ(brighter, "True") << "the particles must be far brighter than the wall for this test";
  EXPECT_GT(median, 64) << check.out;
  EXPECT_LT(median, 250) << check.out;
}

}  // namespace
}  // namespace aquatof
