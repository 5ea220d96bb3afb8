#include "aquatof/recon/pipelines.h"

namespace aquatof {

const std::vector<PipelineSpec>& Pipelines() {
  using C = PipelineCalibration;
  static const std::vector<PipelineSpec> pipelines = {
      {"raw", C::kNone, false, false, false, false,
       "the device's factory intrinsics (the dataset's), pinhole fusion; no corrections"},
      {"calib", C::kPinhole, false, false, false, false,
       "+ a pinhole calibration (`--calib`, model `pinhole`: e.g. calibrated under water, as the "
       "thesis did)"},
      {"median", C::kPinhole, true, false, false, false, "+ median filter"},
      {"thesis", C::kPinhole, true, true, false, false,
       "+ the thesis's ToF correction and refraction correction"},
      {"exact", C::kRefractiveOptional, true, false, false, true,
       "the refractive camera (`--calib` with model `refractive`, else the dataset's housing) + "
       "median filter + the exact inverse + refraction-aware fusion"},
      {"pinhole", C::kPinhole, true, false, true, false,
       "a pinhole calibration (`--calib`, model `pinhole`: calibrated under water) + median filter "
       "+ the pinhole ToF correction (stage 4b); the thesis's camera model with its ToF "
       "correction made exact, which isolates the pinhole's own error (experiment E8)"},
  };
  return pipelines;
}

const PipelineSpec* FindPipeline(const std::string& name) {
  for (const PipelineSpec& p : Pipelines())
    if (name == p.name) return &p;
  return nullptr;
}

std::string PipelineCalibrationText(PipelineCalibration calibration) {
  switch (calibration) {
    case PipelineCalibration::kNone:
      return "none";
    case PipelineCalibration::kPinhole:
      return "pinhole, required";
    case PipelineCalibration::kRefractiveOptional:
      return "refractive, optional";
  }
  return "";
}

std::string PipelineNameList(const char* separator) {
  std::string out;
  for (const PipelineSpec& p : Pipelines())
    out += (out.empty() ? "" : separator) + std::string(p.name);
  return out;
}

}  // namespace aquatof
