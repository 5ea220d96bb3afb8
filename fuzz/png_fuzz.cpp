// A 16-bit depth PNG as reconstruction and calibration read a frame (ReadPng16, through OpenCV).
#include "aquatof/core/image_io.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path file = aquatof::fuzz::WriteInput("depth.png", data, size);
  aquatof::fuzz::ExpectOnlyInputError([&] { aquatof::ReadPng16(file); });
  return 0;
}
