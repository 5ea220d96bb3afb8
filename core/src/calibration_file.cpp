#include "aquatof/core/calibration_file.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "aquatof/core/dataset.h"
#include "aquatof/core/error.h"
#include "aquatof/core/fs.h"

namespace aquatof {
namespace {
using nlohmann::json;

double Number(const std::filesystem::path& file, const json& j, const std::string& key,
              const std::string& path) {
  if (!j.is_object() || !j.contains(key)) throw InputError(file.string(), 0, path + key, "missing");
  if (!j.at(key).is_number()) throw InputError(file.string(), 0, path + key, "expected a number");
  const double v = j.at(key).get<double>();
  if (!std::isfinite(v)) throw InputError(file.string(), 0, path + key, "must be finite");
  return v;
}
}  // namespace

Calibration ReadCalibration(const std::filesystem::path& path, int expected_width,
                            int expected_height) {
  const std::string text = ReadFile(path);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(path.string(), 0, "", std::string("malformed JSON: ") + e.what());
  }
  if (!j.is_object() || j.value("format", std::string()) != kCalibrationFormat)
    throw InputError(path.string(), 0, "format", std::string("expected ") + kCalibrationFormat);
  Calibration c;
  c.model = j.value("model", std::string());
  if (c.model != "pinhole" && c.model != "refractive")
    throw InputError(path.string(), 0, "model", "expected pinhole or refractive");
  if (!j.contains("sensor")) throw InputError(path.string(), 0, "sensor", "missing");
  c.intrinsics.width_px = static_cast<int>(Number(path, j.at("sensor"), "width", "sensor."));
  c.intrinsics.height_px = static_cast<int>(Number(path, j.at("sensor"), "height", "sensor."));
  if (expected_width > 0 &&
      (c.intrinsics.width_px != expected_width || c.intrinsics.height_px != expected_height)) {
    std::ostringstream msg;
    msg << "calibration is for a " << c.intrinsics.width_px << "x" << c.intrinsics.height_px
        << " sensor, the data is " << expected_width << "x" << expected_height;
    throw InputError(path.string(), 0, "sensor", msg.str());
  }
  if (!j.contains("intrinsics")) throw InputError(path.string(), 0, "intrinsics", "missing");
  const json& k = j.at("intrinsics");
  c.intrinsics.fx_px = Number(path, k, "fx", "intrinsics.");
  c.intrinsics.fy_px = Number(path, k, "fy", "intrinsics.");
  c.intrinsics.cx_px = Number(path, k, "cx", "intrinsics.");
  c.intrinsics.cy_px = Number(path, k, "cy", "intrinsics.");
  c.intrinsics.k1 = Number(path, k, "k1", "intrinsics.");
  c.intrinsics.k2 = Number(path, k, "k2", "intrinsics.");
  c.intrinsics.p1 = Number(path, k, "p1", "intrinsics.");
  c.intrinsics.p2 = Number(path, k, "p2", "intrinsics.");
  c.intrinsics.k3 = Number(path, k, "k3", "intrinsics.");
  try {
    c.intrinsics.Check();
  } catch (const InputError& e) {
    throw InputError(path.string(), 0, "intrinsics", e.what());
  }
  if (c.model == "refractive") {
    if (!j.contains("housing")) throw InputError(path.string(), 0, "housing", "missing");
    const json& h = j.at("housing");
    CalibrationHousing ch;
    ch.air_gap_m = Number(path, h, "air_gap_m", "housing.");
    ch.thickness_m = Number(path, h, "thickness_m", "housing.");
    if (!h.contains("normal_in_camera") || !h.at("normal_in_camera").is_array() ||
        h.at("normal_in_camera").size() != 3)
      throw InputError(path.string(), 0, "housing.normal_in_camera", "expected [x, y, z]");
    const json& n = h.at("normal_in_camera");
    ch.normal_in_camera =
        Eigen::Vector3d(n[0].get<double>(), n[1].get<double>(), n[2].get<double>());
    if (std::abs(ch.normal_in_camera.norm() - 1.0) > 1e-6)
      throw InputError(path.string(), 0, "housing.normal_in_camera", "must be a unit vector");
    ch.n_water = Number(path, h, "n_water", "housing.");
    ch.n_water_group = h.contains("n_water_group") ? Number(path, h, "n_water_group", "housing.")
                                                   : ch.n_water * 1.3412 / 1.3274;
    ch.n_port = h.contains("n_port") ? Number(path, h, "n_port", "housing.") : ch.n_port;
    ch.n_port_group =
        h.contains("n_port_group") ? Number(path, h, "n_port_group", "housing.") : ch.n_port_group;
    for (double x : {ch.n_water, ch.n_water_group, ch.n_port, ch.n_port_group})
      if (!(x >= 1.0 && x <= 5.0))
        throw InputError(path.string(), 0, "housing", "indices must be in [1, 5]");
    if (ch.air_gap_m < 0 || ch.thickness_m < 0)
      throw InputError(path.string(), 0, "housing", "distances must be >= 0");
    c.housing = ch;
  }
  if (j.contains("std") && j.at("std").is_object())
    for (const auto& [key, value] : j.at("std").items())
      if (value.is_number()) c.std[key] = value.get<double>();
  c.rms_px = j.value("rms_px", 0.0);
  if (j.contains("images") && j.at("images").is_array())
    for (const json& im : j.at("images"))
      c.images.push_back(
          {im.value("name", std::string()), im.value("rms_px", 0.0), im.value("corners", 0)});
  if (j.contains("failed_images") && j.at("failed_images").is_array())
    for (const json& name : j.at("failed_images"))
      if (name.is_string()) c.failed_images.push_back(name.get<std::string>());
  return c;
}

void WriteCalibration(const std::filesystem::path& path, const Calibration& c, bool force) {
  json j;
  j["format"] = kCalibrationFormat;
  j["model"] = c.model;
  j["sensor"] = {{"width", c.intrinsics.width_px}, {"height", c.intrinsics.height_px}};
  const Intrinsics& k = c.intrinsics;
  j["intrinsics"] = {{"fx", k.fx_px}, {"fy", k.fy_px}, {"cx", k.cx_px},
                     {"cy", k.cy_px}, {"k1", k.k1},    {"k2", k.k2},
                     {"p1", k.p1},    {"p2", k.p2},    {"k3", k.k3}};
  if (c.housing) {
    const CalibrationHousing& h = *c.housing;
    j["housing"] = {{"air_gap_m", h.air_gap_m},
                    {"thickness_m", h.thickness_m},
                    {"normal_in_camera",
                     {h.normal_in_camera.x(), h.normal_in_camera.y(), h.normal_in_camera.z()}},
                    {"n_water", h.n_water},
                    {"n_water_group", h.n_water_group},
                    {"n_port", h.n_port},
                    {"n_port_group", h.n_port_group}};
  }
  j["std"] = c.std;
  j["rms_px"] = c.rms_px;
  json images = json::array();
  for (const CalibrationImageReport& im : c.images)
    images.push_back({{"name", im.name}, {"rms_px", im.rms_px}, {"corners", im.corners}});
  j["images"] = images;
  j["failed_images"] = c.failed_images;
  WriteFileAtomic(path, j.dump(2) + "\n", force);
}

FlatPort::Options PortOptionsFromHousing(const CalibrationHousing& h, FlatPort::Options base) {
  base.air_gap_m = h.air_gap_m;
  base.thickness_m = h.thickness_m;
  base.tilt_rad = TiltFromNormal(h.normal_in_camera);
  base.port.n_phase = h.n_port;
  base.port.n_group = h.n_port_group;
  base.outside.n_phase = h.n_water;
  base.outside.n_group = h.n_water_group;
  return base;
}

CalibrationHousing NominalHousing(const FlatPort::Options& o) {
  CalibrationHousing h;
  h.thickness_m = o.thickness_m;
  h.n_port = o.port.n_phase;
  h.n_port_group = o.port.n_group;
  h.n_water = o.outside.n_phase;
  h.n_water_group = o.outside.n_group;
  return h;
}

}  // namespace aquatof
