#pragma once
// The Kinect v2's own processing between its correlation images and the depth map it reports
// (physics.md section 3): a joint bilateral filter of the demodulated measurements, the decoder,
// then an edge-aware filter that removes mixed ("flying") pixels. The behaviour and the default
// thresholds follow what libfreenect2's CPU depth processor documents; the code is our own.
// Options: DeviceFilterOptions (tof.h), scene keys sensor.decoder.*.
#include <cstdint>
#include <vector>

#include "aquatof/core/tof.h"

namespace aquatof {

// One frame of demodulated measurements, row-major. A pixel without a measurement (no return,
// the housing's frame) holds zero I + iQ.
struct DemodulatedImage {
  int width = 0, height = 0;
  std::vector<Demodulated> px;
  std::size_t index(int u, int v) const { return static_cast<std::size_t>(v) * width + u; }
};

// The joint bilateral filter (DeviceFilterOptions::bilateral_*): `out` the filtered image,
// `edge_ok` per pixel whether it passed the edge test (1) or not (0). The one-pixel border is
// copied unfiltered and passes. Amplitudes in DN are (2/3) |I + iQ| / gain_e_per_dn.
void BilateralFilter(const DemodulatedImage& in, const DeviceFilterOptions& options,
                     double gain_e_per_dn, DemodulatedImage* out,
                     std::vector<std::uint8_t>* edge_ok);

// The edge-aware filter (DeviceFilterOptions::edge_*) on a decoded frame: z_m the reported Z
// (0 = invalid), amplitude_sum_dn the sum of the three frequencies' amplitudes after the
// bilateral filter, edge_ok its edge test (nullptr: every pixel passed). Returns per pixel
// whether it is removed (1). The one-pixel border is kept.
std::vector<std::uint8_t> EdgeAwareFilter(int width, int height, const std::vector<double>& z_m,
                                          const std::vector<double>& amplitude_sum_dn,
                                          const std::vector<std::uint8_t>* edge_ok,
                                          const DeviceFilterOptions& options);

// A frame as the device decodes it: the bilateral filter (when options.bilateral), the decoder,
// then the edge-aware filter (when options.edge), over the pixels `measured` marks (others stay
// kNoReturn). z_per_path per pixel as the decoder takes it; `z_m` is the reported Z, unrounded,
// 0 where invalid; removed pixels get kEdgeFilter.
struct DecodedImage {
  std::vector<double> z_m;
  std::vector<InvalidReason> reason;
};
void DecodeImage(const DemodulatedImage& in, const std::vector<std::uint8_t>& measured,
                 const std::vector<double>& z_per_path, const Decoder& decoder,
                 const DeviceFilterOptions& options, double gain_e_per_dn, DecodedImage* out);

}  // namespace aquatof
