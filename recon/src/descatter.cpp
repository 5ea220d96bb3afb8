#include "aquatof/recon/descatter.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "aquatof/core/error.h"
#include "aquatof/core/json_reader.h"

namespace aquatof {
namespace {

using nlohmann::json;

constexpr const char* kRawChannels[kNumCorrelationImages] = {
    "c80_0", "c80_1", "c80_2", "c16_0", "c16_1", "c16_2", "c120_0", "c120_1", "c120_2"};

// The first leaf (key path) where two JSON values differ, or "" when they are equal.
std::string FirstDifference(const json& a, const json& b, const std::string& path) {
  if (a.is_object() && b.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it) {
      const std::string key = path.empty() ? it.key() : path + "." + it.key();
      if (!b.contains(it.key())) return key;
      const std::string d = FirstDifference(it.value(), b.at(it.key()), key);
      if (!d.empty()) return d;
    }
    for (auto it = b.begin(); it != b.end(); ++it)
      if (!a.contains(it.key())) return path.empty() ? it.key() : path + "." + it.key();
    return "";
  }
  if (a.is_array() && b.is_array() && a.size() == b.size()) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string d = FirstDifference(a[i], b[i], path + "." + std::to_string(i));
      if (!d.empty()) return d;
    }
    return "";
  }
  return a == b ? "" : (path.empty() ? "(root)" : path);
}

DeviceFilterOptions ReadFilters(const JsonNode& f) {
  DeviceFilterOptions o;
  o.bilateral = f.Bool("bilateral");
  o.bilateral_sigma_px = f.Number("bilateral_sigma_px");
  o.bilateral_amplitude_threshold_dn = f.Number("bilateral_amplitude_threshold_dn");
  o.bilateral_exponent = f.Number("bilateral_exponent");
  o.bilateral_max_edge = f.Number("bilateral_max_edge");
  o.edge = f.Bool("edge");
  o.edge_amplitude_mean_min_dn = f.Number("edge_amplitude_mean_min_dn");
  o.edge_amplitude_relative_std = f.Number("edge_amplitude_relative_std");
  o.edge_near_delta_m = f.Number("edge_near_delta_m");
  o.edge_far_delta_m = f.Number("edge_far_delta_m");
  o.edge_max_delta_m = f.Number("edge_max_delta_m");
  o.edge_mean_delta_m = f.Number("edge_mean_delta_m");
  return o;
}

}  // namespace

RawDecoding ReadRawDecoding(const std::filesystem::path& directory) {
  const JsonNode root = JsonNode::Load(directory / "dataset.json");
  RawDecoding d;
  const std::vector<double> hz = root.At("modulation_hz").Numbers(kNumFrequencies);
  for (int f = 0; f < kNumFrequencies; ++f) d.modulation.frequency_hz[f] = hz[f];
  d.modulation.speed_of_light_m_per_s = root.Number("speed_of_light_m_per_s");
  const JsonNode sensor = root.At("sensor");
  d.noise.gain_e_per_dn = sensor.Number("gain_e_per_dn");
  d.noise.read_noise_e = sensor.Number("read_noise_e");
  d.noise.ambient_e = sensor.Number("ambient_e");
  d.noise.full_well_e = sensor.Number("full_well_e");
  d.noise.modulation_contrast = sensor.Number("modulation_contrast");
  const JsonNode dec = sensor.At("decoder");
  d.decoder.individual_amplitude_threshold_dn = dec.Number("individual_amplitude_threshold_dn");
  d.decoder.summed_amplitude_threshold_dn = dec.Number("summed_amplitude_threshold_dn");
  const std::vector<double> consistency = dec.At("consistency_deg").Numbers(2);
  d.decoder.consistency_min_rad = consistency[0] * kPi / 180.0;
  d.decoder.consistency_max_rad = consistency[1] * kPi / 180.0;
  d.decoder.consistency_scale = dec.Number("consistency_scale");
  d.decoder.consistency_exponent = dec.Number("consistency_exponent");
  const std::vector<double> range = dec.At("range_m").Numbers(2);
  d.decoder.min_z_m = range[0];
  d.decoder.max_z_m = range[1];
  d.decoder.apply_amplitude_thresholds = dec.Bool("amplitude_thresholds_applied");
  d.decoder.filters = ReadFilters(dec.At("filters"));
  try {
    d.modulation.Check();
    d.noise.Check();
    d.decoder.Check();
  } catch (const InputError& e) {
    root.FailAt(e.key(), e.message());
  }
  const JsonNode frames = root.At("frames");
  if (!frames.IsArray() || frames.size() == 0) frames.Fail("expected a non-empty list");
  for (const JsonNode& frame : frames.Elements()) {
    if (!frame.Has("raw"))
      frame.FailAt("raw", "no raw correlations (render the dataset with --raw)");
    d.raw_frames.push_back(directory / frame.String("raw"));
  }
  return d;
}

BackscatterReference ReadBackscatterReference(const std::filesystem::path& dataset_directory,
                                              const std::filesystem::path& reference_directory) {
  const JsonNode data = JsonNode::Load(dataset_directory / "dataset.json");
  const JsonNode ref = JsonNode::Load(reference_directory / "dataset.json");
  // The same sensor, water and housing: the near field depends on all of them (the water first:
  // the housing record repeats its optics).
  for (const char* key :
       {"sensor", "medium", "housing", "modulation_hz", "speed_of_light_m_per_s"}) {
    if (!ref.Has(key)) ref.FailAt(key, "missing");
    if (!data.Has(key)) data.FailAt(key, "missing");
    const std::string d = FirstDifference(ref.At(key).value(), data.At(key).value(), key);
    if (!d.empty())
      throw InputError(ref.file(), 0, d,
                       "differs from " + data.file() +
                           ": a backscatter reference must come from the same sensor, housing "
                           "and water");
  }
  const RawDecoding decoding = ReadRawDecoding(reference_directory);
  const JsonNode sensor = ref.At("sensor");
  BackscatterReference out;
  out.width = static_cast<int>(sensor.Integer("width"));
  out.height = static_cast<int>(sensor.Integer("height"));
  out.iq.assign(static_cast<std::size_t>(out.width) * out.height, PhasorTriple{});
  for (const std::filesystem::path& file : decoding.raw_frames) {
    const ExrImage raw = ReadRawFrame(file, out.width, out.height);
    for (std::size_t i = 0; i < out.iq.size(); ++i) {
      Correlations c;
      for (int f = 0; f < kNumFrequencies; ++f)
        for (int k = 0; k < kNumPhaseSteps; ++k)
          c.m[f][k] =
              static_cast<double>(
                  raw.channels[static_cast<std::size_t>(f * kNumPhaseSteps + k)].pixels[i]) *
              decoding.noise.gain_e_per_dn;
      const Demodulated d = aquatof::Demodulate(c);
      for (int f = 0; f < kNumFrequencies; ++f) out.iq[i][f] += d.iq[f];
    }
    ++out.frames;
  }
  const double inv = 1.0 / out.frames;
  for (PhasorTriple& p : out.iq)
    for (Phasor& x : p) x *= inv;
  return out;
}

ExrImage ReadRawFrame(const std::filesystem::path& file, int width, int height) {
  ExrImage in = ReadExr(file);
  if (in.width != width || in.height != height)
    throw InputError(file.string(), 0, "",
                     "size " + std::to_string(in.width) + "x" + std::to_string(in.height) +
                         ", the dataset's is " + std::to_string(width) + "x" +
                         std::to_string(height));
  ExrImage out;
  out.width = width;
  out.height = height;
  for (const char* name : kRawChannels) {
    auto it = std::find_if(in.channels.begin(), in.channels.end(),
                           [&](const ExrChannel& c) { return c.name == name; });
    if (it == in.channels.end())
      throw InputError(file.string(), 0, name, "missing raw correlation channel");
    out.channels.push_back(std::move(*it));
  }
  return out;
}

RawDepthDecoder::RawDepthDecoder(const RawDecoding& decoding, std::vector<double> z_per_path,
                                 int width, int height, const BackscatterReference* reference)
    : decoding_(decoding),
      decoder_(decoding.modulation, decoding.noise, decoding.decoder),
      z_per_path_(std::move(z_per_path)),
      width_(width),
      height_(height),
      reference_(reference) {}

void RawDepthDecoder::Demodulate(const ExrImage& raw, DemodulatedImage* out,
                                 std::vector<std::uint8_t>* measured) const {
  const std::size_t n = static_cast<std::size_t>(width_) * height_;
  out->width = width_;
  out->height = height_;
  out->px.resize(n);
  measured->resize(n);
  const double gain = decoding_.noise.gain_e_per_dn;
  const double full_well = decoding_.noise.full_well_e;
  std::array<const float*, kNumCorrelationImages> ch{};
  for (int i = 0; i < kNumCorrelationImages; ++i)
    ch[static_cast<std::size_t>(i)] = raw.channels[static_cast<std::size_t>(i)].pixels.data();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i < r.end(); ++i) {
                        Correlations c;
                        bool any = false;
                        for (int f = 0; f < kNumFrequencies; ++f)
                          for (int k = 0; k < kNumPhaseSteps; ++k) {
                            const float x = ch[static_cast<std::size_t>(f * kNumPhaseSteps + k)][i];
                            any |= x != 0.0f;
                            c.m[f][k] = static_cast<double>(x) * gain;
                            c.saturated |= c.m[f][k] >= full_well;
                          }
                        // A pixel the housing's frame blocks has no measurement (all zero).
                        (*measured)[i] = any ? 1 : 0;
                        Demodulated d = any ? aquatof::Demodulate(c) : Demodulated{};
                        if (any && reference_)
                          for (int f = 0; f < kNumFrequencies; ++f) d.iq[f] -= reference_->iq[i][f];
                        out->px[i] = d;
                      }
                    });
}

ImageU16 RawDepthDecoder::Decode(const DemodulatedImage& demodulated,
                                 const std::vector<std::uint8_t>& measured,
                                 double depth_scale) const {
  DecodedImage decoded;
  DecodeImage(demodulated, measured, z_per_path_, decoder_, decoding_.decoder.filters,
              decoding_.noise.gain_e_per_dn, &decoded);
  ImageU16 png;
  png.width = width_;
  png.height = height_;
  png.pixels.resize(decoded.z_m.size());
  // The device reports whole millimetres (the renderer rounds the same way).
  for (std::size_t i = 0; i < decoded.z_m.size(); ++i) {
    const double mm = std::round(decoded.z_m[i] * 1000.0) / 1000.0;
    png.pixels[i] =
        static_cast<std::uint16_t>(std::clamp(std::round(mm * depth_scale), 0.0, 65535.0));
  }
  return png;
}

ImageU16 RawDepthDecoder::operator()(const ExrImage& raw, double depth_scale) const {
  DemodulatedImage d;
  std::vector<std::uint8_t> measured;
  Demodulate(raw, &d, &measured);
  return Decode(d, measured, depth_scale);
}

}  // namespace aquatof
