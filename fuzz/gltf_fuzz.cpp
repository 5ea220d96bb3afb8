// A scene's glTF asset as `aquatof render` loads it (LoadGltf through tinygltf, then the
// conversion to our mesh and its Check). Input starting with the GLB magic is written as .glb,
// anything else as .gltf (tinygltf chooses the parser by the extension). The seeds' external
// buffer, asset/square.bin (a unit square: 4 float positions, 6 u16 indices), sits beside it.
#include <cstring>

#include "aquatof/sim/gltf_loader.h"
#include "fuzz_util.h"

namespace {
void WriteSquareBuffer() {
  const float positions[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  const std::uint16_t indices[6] = {0, 1, 2, 0, 2, 3};
  std::uint8_t bytes[sizeof(positions) + sizeof(indices)];
  std::memcpy(bytes, positions, sizeof(positions));
  std::memcpy(bytes + sizeof(positions), indices, sizeof(indices));
  aquatof::fuzz::WriteInput("asset/square.bin", bytes, sizeof(bytes));
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool buffer_written = (WriteSquareBuffer(), true);
  (void)buffer_written;
  const bool glb = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  const std::filesystem::path file =
      aquatof::fuzz::WriteInput(glb ? "asset/model.glb" : "asset/model.gltf", data, size);
  aquatof::fuzz::ExpectOnlyInputError([&] {
    const aquatof::TriangleMesh mesh = aquatof::LoadGltf(file, aquatof::fuzz::WorkDir(), 0.5f);
    mesh.Check(file.string());
  });
  return 0;
}
