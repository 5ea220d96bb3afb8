// calib.json as `aquatof reconstruct --calib` reads it: against the Kinect v2's 512 x 424 sensor.
#include "aquatof/core/calibration_file.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path file = aquatof::fuzz::WriteInput("calib.json", data, size);
  aquatof::fuzz::ExpectOnlyInputError([&] { aquatof::ReadCalibration(file, 512, 424); });
  return 0;
}
