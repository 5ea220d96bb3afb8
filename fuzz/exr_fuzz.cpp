// A frame's EXR (truth channels) as the sweep's measurements read it (ReadExr, through OpenEXR).
#include "aquatof/core/image_io.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path file = aquatof::fuzz::WriteInput("frame.exr", data, size);
  aquatof::fuzz::ExpectOnlyInputError([&] { aquatof::ReadExr(file); });
  return 0;
}
