#include "aquatof/core/dataset.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "aquatof/core/error.h"
#include "aquatof/core/fs.h"

namespace aquatof {
namespace {

using nlohmann::json;

json ParseJson(const std::filesystem::path& path) {
  const std::string text = ReadFile(path);
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(path.string(), 0, "", std::string("malformed JSON: ") + e.what());
  }
}

// Typed access with the key path in the error.
struct JsonReader {
  std::filesystem::path file;
  const json& At(const json& j, const std::string& key, const std::string& path) const {
    if (!j.is_object() || !j.contains(key))
      throw InputError(file.string(), 0, path + key, "missing");
    return j.at(key);
  }
  double Number(const json& j, const std::string& key, const std::string& path) const {
    const json& v = At(j, key, path);
    if (!v.is_number()) throw InputError(file.string(), 0, path + key, "expected a number");
    return v.get<double>();
  }
  Eigen::Vector3d Vec3(const json& j, const std::string& key, const std::string& path) const {
    const json& v = At(j, key, path);
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() ||
        !v[2].is_number())
      throw InputError(file.string(), 0, path + key, "expected [x, y, z]");
    return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
  }
  std::string String(const json& j, const std::string& key, const std::string& path) const {
    const json& v = At(j, key, path);
    if (!v.is_string()) throw InputError(file.string(), 0, path + key, "expected a string");
    return v.get<std::string>();
  }
};

Intrinsics ReadIntrinsics(const JsonReader& r, const json& k, const std::string& path, int w,
                          int h) {
  Intrinsics in;
  in.width_px = w;
  in.height_px = h;
  in.fx_px = r.Number(k, "fx", path);
  in.fy_px = r.Number(k, "fy", path);
  in.cx_px = r.Number(k, "cx", path);
  in.cy_px = r.Number(k, "cy", path);
  in.k1 = r.Number(k, "k1", path);
  in.k2 = r.Number(k, "k2", path);
  in.p1 = r.Number(k, "p1", path);
  in.p2 = r.Number(k, "p2", path);
  in.k3 = r.Number(k, "k3", path);
  try {
    in.Check();
  } catch (const InputError& e) {
    throw InputError(r.file.string(), 0, path, e.what());
  }
  return in;
}

void ReadHousing(const JsonReader& r, const json& root, Dataset* d) {
  const json* medium = nullptr;
  if (root.contains("medium") && root.at("medium").is_object()) medium = &root.at("medium");
  MediumOptics outside;
  if (medium) {
    outside.n_phase = r.Number(*medium, "n_phase", "medium.");
    outside.n_group = r.Number(*medium, "n_group", "medium.");
  }
  const bool present = root.contains("housing") && root.at("housing").is_object() &&
                       root.at("housing").value("present", true);
  d->has_housing = present;
  FlatPort::Options o;
  o.outside = outside;
  if (present) {
    const json& h = root.at("housing");
    o.air_gap_m = r.Number(h, "air_gap_m", "housing.");
    o.thickness_m = r.Number(h, "thickness_m", "housing.");
    const Eigen::Vector3d n = r.Vec3(h, "normal_in_camera", "housing.");
    if (std::abs(n.norm() - 1.0) > 1e-6)
      throw InputError(r.file.string(), 0, "housing.normal_in_camera", "must be a unit vector");
    o.tilt_rad = TiltFromNormal(n);
    o.port.n_phase = r.Number(h, "n_phase", "housing.");
    o.port.n_group = r.Number(h, "n_group", "housing.");
    if (h.contains("window_m")) {
      const json& w = h.at("window_m");
      if (!w.is_array() || w.size() != 2)
        throw InputError(r.file.string(), 0, "housing.window_m", "expected [width, height]");
      o.window_width_m = w[0].get<double>();
      o.window_height_m = w[1].get<double>();
    }
  } else {
    o.air_gap_m = 0;
    o.thickness_m = 0;
    o.port = MediumOptics{};
  }
  try {
    o.Check();
  } catch (const InputError& e) {
    throw InputError(r.file.string(), 0, "", e.what());
  }
  d->housing = o;
}

Rigid3 ReadPose(const JsonReader& r, const json& p, const std::string& path) {
  Rigid3 pose;
  pose.translation = r.Vec3(p, "translation_m", path);
  const json& q = r.At(p, "rotation_xyzw", path);
  if (!q.is_array() || q.size() != 4)
    throw InputError(r.file.string(), 0, path + "rotation_xyzw", "expected [x, y, z, w]");
  pose.rotation = Eigen::Quaterniond(q[3].get<double>(), q[0].get<double>(), q[1].get<double>(),
                                     q[2].get<double>());
  if (std::abs(pose.rotation.norm() - 1.0) > 1e-3)
    throw InputError(r.file.string(), 0, path + "rotation_xyzw", "not a unit quaternion");
  pose.rotation.normalize();
  return pose;
}

std::vector<std::pair<double, std::string>> ReadDepthList(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), 0, "", "cannot open");
  std::vector<std::pair<double, std::string>> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream s(line);
    double t = 0;
    std::string file;
    if (!(s >> t >> file)) throw InputError(path.string(), n, "", "expected 'timestamp filename'");
    out.emplace_back(t, file);
  }
  if (out.empty()) throw InputError(path.string(), 0, "", "no frames listed");
  return out;
}

std::vector<std::pair<double, Rigid3>> ReadTum(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), 0, "", "cannot open");
  std::vector<std::pair<double, Rigid3>> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream s(line);
    double v[8];
    for (double& x : v)
      if (!(s >> x))
        throw InputError(path.string(), n, "", "expected 'timestamp tx ty tz qx qy qz qw'");
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3)
      throw InputError(path.string(), n, "", "not a unit quaternion");
    out.emplace_back(v[0], Rigid3{q.normalized(), Eigen::Vector3d(v[1], v[2], v[3])});
  }
  return out;
}

void CheckFramesExist(Dataset* d) {
  for (const DatasetFrame& f : d->frames)
    if (!std::filesystem::is_regular_file(f.depth_png))
      throw InputError(f.depth_png.string(), 0, "", "depth frame listed but missing");
}

}  // namespace

Eigen::Vector2d TiltFromNormal(const Eigen::Vector3d& n) {
  // normal = Ry(ty) Rx(tx) z = (sin ty cos tx, -sin tx, cos ty cos tx).
  return {-std::asin(std::clamp(n.y(), -1.0, 1.0)), std::atan2(n.x(), n.z())};
}

bool Dataset::has_ground_truth_poses() const {
  if (frames.empty()) return false;
  for (const DatasetFrame& f : frames)
    if (!f.world_from_camera) return false;
  return true;
}

FlatPort Dataset::MakePort() const {
  return has_housing ? FlatPort(housing) : FlatPort::Bare(housing.outside);
}

Dataset ReadDataset(const std::filesystem::path& dir) {
  if (!std::filesystem::is_directory(dir)) throw InputError(dir.string(), 0, "", "not a directory");
  Dataset d;
  d.directory = dir;
  const std::filesystem::path dataset_json = dir / "dataset.json";
  const std::filesystem::path sequence_json = dir / "sequence.json";
  if (std::filesystem::exists(dataset_json)) {
    const json root = ParseJson(dataset_json);
    const JsonReader r{dataset_json};
    d.kind = r.String(root, "format", "");
    if (d.kind != "aquatof-dataset/1")
      throw InputError(dataset_json.string(), 0, "format", "unsupported format '" + d.kind + "'");
    const json& sensor = r.At(root, "sensor", "");
    const int w = static_cast<int>(r.Number(sensor, "width", "sensor."));
    const int h = static_cast<int>(r.Number(sensor, "height", "sensor."));
    d.intrinsics =
        ReadIntrinsics(r, r.At(sensor, "intrinsics", "sensor."), "sensor.intrinsics.", w, h);
    d.depth_scale = r.Number(root, "depth_scale", "");
    if (root.contains("speed_of_light_m_per_s"))
      d.modulation_speed_of_light_m_per_s = r.Number(root, "speed_of_light_m_per_s", "");
    ReadHousing(r, root, &d);
    const json& frames = r.At(root, "frames", "");
    if (!frames.is_array() || frames.empty())
      throw InputError(dataset_json.string(), 0, "frames", "expected a non-empty list");
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const std::string path = "frames." + std::to_string(i) + ".";
      DatasetFrame f;
      f.index = static_cast<int>(i);
      f.timestamp_s = r.Number(frames[i], "timestamp_s", path);
      f.depth_png = dir / r.String(frames[i], "depth", path);
      if (frames[i].contains("exr")) f.exr = dir / r.String(frames[i], "exr", path);
      if (frames[i].contains("world_from_camera"))
        f.world_from_camera =
            ReadPose(r, frames[i].at("world_from_camera"), path + "world_from_camera.");
      d.frames.push_back(f);
    }
    if (std::filesystem::exists(dir / "truth.ply")) d.truth_ply = dir / "truth.ply";
  } else if (std::filesystem::exists(sequence_json)) {
    const json root = ParseJson(sequence_json);
    const JsonReader r{sequence_json};
    d.kind = r.String(root, "format", "");
    if (d.kind != "aquatof-sequence/1")
      throw InputError(sequence_json.string(), 0, "format", "unsupported format '" + d.kind + "'");
    const int w = static_cast<int>(r.Number(root, "width", ""));
    const int h = static_cast<int>(r.Number(root, "height", ""));
    d.intrinsics = ReadIntrinsics(r, r.At(root, "intrinsics", ""), "intrinsics.", w, h);
    d.depth_scale = r.Number(root, "depth_scale", "");
    if (!(d.depth_scale > 0))
      throw InputError(sequence_json.string(), 0, "depth_scale", "must be > 0");
    ReadHousing(r, root, &d);
    const auto list = ReadDepthList(dir / "depth.txt");
    std::vector<std::pair<double, Rigid3>> gt;
    if (std::filesystem::exists(dir / "groundtruth.txt")) gt = ReadTum(dir / "groundtruth.txt");
    for (std::size_t i = 0; i < list.size(); ++i) {
      DatasetFrame f;
      f.index = static_cast<int>(i);
      f.timestamp_s = list[i].first;
      f.depth_png = dir / list[i].second;
      double best = 0.02;
      for (const auto& [t, pose] : gt)
        if (std::abs(t - f.timestamp_s) <= best) {
          best = std::abs(t - f.timestamp_s);
          f.world_from_camera = pose;
        }
      d.frames.push_back(f);
    }
  } else {
    throw InputError(dir.string(), 0, "", "neither dataset.json nor sequence.json found");
  }
  CheckFramesExist(&d);
  return d;
}

ImageU16 ReadDepthFrame(const Dataset& dataset, const DatasetFrame& frame) {
  ImageU16 img = ReadPng16(frame.depth_png);
  if (img.width != dataset.intrinsics.width_px || img.height != dataset.intrinsics.height_px) {
    std::ostringstream msg;
    msg << "depth image is " << img.width << "x" << img.height << ", the dataset's sensor is "
        << dataset.intrinsics.width_px << "x" << dataset.intrinsics.height_px;
    throw InputError(frame.depth_png.string(), 0, "", msg.str());
  }
  return img;
}

}  // namespace aquatof
