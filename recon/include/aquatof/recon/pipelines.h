#pragma once
// The pipelines of `aquatof reconstruct`, declared once (conventions.md item 17): each names the
// calibration it needs and its stages; reconstruct, the experiment cells and the summaries look
// a pipeline up here instead of comparing names.
#include <string>
#include <vector>

namespace aquatof {

enum class PipelineCalibration {
  kNone,                // the device's own intrinsics; a --calib given is checked, then unused
  kPinhole,             // a pinhole calibration (--calib, model pinhole) is required
  kRefractiveOptional,  // a refractive calibration (model refractive), else the dataset's housing
};

struct PipelineSpec {
  const char* name;
  PipelineCalibration calibration;
  bool median;              // median filter of the depth PNG
  bool thesis;              // the thesis's ToF and refraction corrections
  bool pinhole_tof;         // the ToF correction a pinhole can make (PinholeTofCorrection)
  bool refractive;          // the exact inverse and refraction-aware fusion (else pinhole fusion)
  const char* description;  // one line, for documentation
};

// Every pipeline, in documentation order: raw, calib, median, thesis, exact, pinhole.
const std::vector<PipelineSpec>& Pipelines();
// The pipeline called `name`, or nullptr.
const PipelineSpec* FindPipeline(const std::string& name);
// The calibration column of recon/README.md's pipeline table: "none", "pinhole, required",
// "refractive, optional".
std::string PipelineCalibrationText(PipelineCalibration calibration);
// "raw, calib, median, thesis, exact, pinhole" (for messages) and "raw | calib | ..." (--help).
std::string PipelineNameList(const char* separator = ", ");

}  // namespace aquatof
