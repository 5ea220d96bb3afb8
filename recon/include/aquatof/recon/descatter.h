#pragma once
// Descattering from raw correlations (physics.md section 8, "Descattering"): for a static
// housing and water the near-field returns (volume backscatter, port reflection) are, to first
// order, the same in every frame, so their phasor B_f(pixel), measured in a reference capture
// pointed into open water, is subtracted from each frame's demodulated I + iQ per frequency
// before the device's decode (core's decoder and device filters, as dataset.json configures
// them). The result is the reported Z the device would give without the near field, which the
// pipelines then correct as usual.
//
// Both datasets must be rendered (or recorded) with raw correlations (`render --raw`:
// raw/NNNNNN.exr, channels c80_0 .. c120_2 in DN). The reference must come from the same sensor,
// housing and water: dataset.json's `sensor`, `housing`, `medium`, `modulation_hz` and
// `speed_of_light_m_per_s` must agree.
#include <cstdint>
#include <filesystem>
#include <vector>

#include "aquatof/core/dataset.h"
#include "aquatof/core/device_filters.h"
#include "aquatof/core/image_io.h"
#include "aquatof/core/tof.h"

namespace aquatof {

// What decoding a dataset's raw frames needs, from its dataset.json.
struct RawDecoding {
  ModulationOptions modulation;
  SensorNoiseOptions noise;
  DecoderOptions decoder;  // with decoder.filters as applied when it was rendered
  std::vector<std::filesystem::path> raw_frames;  // absolute, per frame of dataset.json
};
// InputError naming dataset.json and the key when a key is missing or the frames have no raw/.
RawDecoding ReadRawDecoding(const std::filesystem::path& dataset_directory);

// The near-field offset: per pixel and frequency the mean demodulated I + iQ (electrons) over
// the reference's frames.
struct BackscatterReference {
  int width = 0, height = 0, frames = 0;
  std::vector<PhasorTriple> iq;
};
// Reads the reference after checking it against the dataset (InputError naming the
// reference's dataset.json and the first key that differs).
BackscatterReference ReadBackscatterReference(const std::filesystem::path& dataset_directory,
                                              const std::filesystem::path& reference_directory);

// One raw frame to reported Z, optionally minus the reference's offset.
class RawDepthDecoder {
 public:
  // z_per_path: per pixel 1 / sqrt(xu^2 + yu^2 + 1) (RefractiveCamera::PixelRay).
  RawDepthDecoder(const RawDecoding& decoding, std::vector<double> z_per_path, int width,
                  int height, const BackscatterReference* reference);
  // The frame's demodulated measurements minus the offset, and which pixels were measured.
  void Demodulate(const ExrImage& raw, DemodulatedImage* out,
                  std::vector<std::uint8_t>* measured) const;
  // The device's decode of them: reported Z in PNG units (whole mm at depth_scale 1000).
  ImageU16 Decode(const DemodulatedImage& demodulated, const std::vector<std::uint8_t>& measured,
                  double depth_scale) const;
  ImageU16 operator()(const ExrImage& raw, double depth_scale) const;

 private:
  RawDecoding decoding_;
  Decoder decoder_;
  std::vector<double> z_per_path_;
  int width_, height_;
  const BackscatterReference* reference_;
};

// Reads raw/NNNNNN.exr: nine channels of the dataset's size (InputError naming the file).
ExrImage ReadRawFrame(const std::filesystem::path& file, int width, int height);

}  // namespace aquatof
