// Writes the generated seed corpora of the harnesses into OUT/<harness>/ with our own writers, so
// every seed is a file aquatof itself would write (or read): the /2 formats of the golden /1
// files in tests/core/data, a sequence.json /2 with the housing of a rendered dataset, and small
// PNG, EXR and PLY files (a few pixels, a square), small enough for libFuzzer to mutate quickly.
// Usage: make_seeds OUT SOURCE_DIR [RENDERED_DATASET_DIR]
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "aquatof/core/calibration_file.h"
#include "aquatof/core/dataset.h"
#include "aquatof/core/housing.h"
#include "aquatof/core/image_io.h"
#include "aquatof/core/mesh.h"

namespace fs = std::filesystem;
using aquatof::ImageU16;

namespace {

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

nlohmann::json IntrinsicsJson(const aquatof::Intrinsics& k) {
  return {{"fx", k.fx_px}, {"fy", k.fy_px}, {"cx", k.cx_px}, {"cy", k.cy_px}, {"k1", k.k1},
          {"k2", k.k2},    {"p1", k.p1},    {"p2", k.p2},    {"k3", k.k3}};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: make_seeds OUT SOURCE_DIR [RENDERED_DATASET_DIR]\n");
    return 2;
  }
  const fs::path out = argv[1];
  const fs::path data = fs::path(argv[2]) / "tests" / "core" / "data";
  try {
    for (const char* name : {"calib_v1_pinhole", "calib_v1_refractive"}) {
      fs::create_directories(out / "calib_json");
      aquatof::WriteCalibration(out / "calib_json" / (std::string(name) + "_as_v2.json"),
                                aquatof::ReadCalibration(data / (std::string(name) + ".json")),
                                true);
    }

    ImageU16 png;
    png.width = 8;
    png.height = 4;
    for (int i = 0; i < png.width * png.height; ++i)
      png.pixels.push_back(static_cast<std::uint16_t>(500 + 37 * i));
    aquatof::WritePng16(out / "png" / "8x4.png", png);

    aquatof::ExrImage exr;
    exr.width = 4;
    exr.height = 2;
    for (const char* channel : {"Z", "range_m", "albedo"}) {
      aquatof::ExrChannel c{channel, {}};
      for (int i = 0; i < exr.width * exr.height; ++i) c.pixels.push_back(0.5f + 0.125f * i);
      exr.channels.push_back(c);
    }
    fs::create_directories(out / "exr");
    aquatof::WriteExr(out / "exr" / "4x2.exr", exr);

    aquatof::TriangleMesh square;
    square.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    square.triangles = {{0, 1, 2}, {0, 2, 3}};
    square.SetUniformAlbedo(0.5f);
    aquatof::WritePlyBinary(out / "ply" / "square_binary.ply", square);
    WriteText(out / "ply" / "square_ascii.ply",
              "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
              "property float z\nelement face 2\nproperty list uchar int vertex_indices\n"
              "property float nir_albedo\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n"
              "3 0 1 2 0.5\n3 0 2 3 0.25\n");
    WriteText(out / "ply" / "coloured_ascii.ply",
              "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
              "property double z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
              "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
              "0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n3 0 1 2\n");

    if (argc > 3) {
      const aquatof::Dataset d = aquatof::ReadDataset(argv[3]);
      nlohmann::json seq = {{"format", aquatof::kSequenceFormat},
                            {"depth_scale", d.depth_scale},
                            {"intrinsics", IntrinsicsJson(d.intrinsics)},
                            {"width", d.intrinsics.width_px},
                            {"height", d.intrinsics.height_px},
                            {"housing", aquatof::HousingToJson(d.housing)}};
      WriteText(out / "sequence_json" / "rendered_v2.json", seq.dump(1));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
