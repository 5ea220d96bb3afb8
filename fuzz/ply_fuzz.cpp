// A PLY mesh as `aquatof score` (ReadPly) and `aquatof snapshot` (ReadColouredPly, which
// re-reads the header for the colour layout) read it.
#include "aquatof/core/mesh.h"
#include "aquatof/score/coloured_ply.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path file = aquatof::fuzz::WriteInput("mesh.ply", data, size);
  aquatof::fuzz::ExpectOnlyInputError([&] { aquatof::ReadPly(file); });
  aquatof::fuzz::ExpectOnlyInputError([&] { aquatof::ReadColouredPly(file); });
  return 0;
}
