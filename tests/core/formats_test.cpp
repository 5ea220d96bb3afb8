// dataset.json, sequence.json and calib.json: the /1 files written before the Housing record still
// read (golden files in tests/core/data, made by aquatof at fecd2b2; README.md there says how to
// regenerate them), the /2 files hold the same Housing object (a /2 calib.json made at caccb59,
// before images[] counted the corners left out, still reads), and malformed or mistyped files
// are bad input naming the file and the key path. Oracles: the values the golden files hold
// (their housing's numbers, and the scene they were rendered from: tilt (2, -1) deg, gap 2 mm),
// the write-read round trip (bit-identical), and the documented messages.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "aquatof/core/calibration_file.h"
#include "aquatof/core/constants.h"
#include "aquatof/core/dataset.h"
#include "aquatof/core/image_io.h"
#include "aquatof/core/media.h"
#include "aquatof/core/port.h"
#include "common/housing_util.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::ErrorOf;

fs::path Golden(const std::string& name) {
  return fs::path(AQUATOF_SOURCE_DIR) / "tests" / "core" / "data" / name;
}

json ReadJson(const fs::path& path) {
  return json::parse(testing::ReadText(path));
}

// A dataset directory with `meta` as dataset.json (or sequence.json) and blank depth frames.
fs::path DatasetDir(const testing::TempDir& tmp, const std::string& file, const json& meta) {
  const fs::path dir = tmp.path() / "data";
  fs::create_directories(dir / "depth");
  testing::WriteText(dir / file, meta.dump(2));
  ImageU16 blank;
  blank.width = 512;
  blank.height = 424;
  blank.pixels.assign(512 * 424, 0);
  WritePng16(dir / "depth" / "000000.png", blank);
  if (file == "sequence.json") testing::WriteText(dir / "depth.txt", "0.0 depth/000000.png\n");
  return dir;
}

TEST(Formats, DatasetV1StillReads) {
  const testing::TempDir tmp;
  const json v1 = ReadJson(Golden("dataset_v1_tilted.json"));
  const Dataset d = ReadDataset(DatasetDir(tmp, "dataset.json", v1));
  EXPECT_EQ(d.kind, "aquatof-dataset/1");
  const Housing& h = d.housing;
  EXPECT_TRUE(h.present);
  EXPECT_EQ(h.air_gap_m, 0.002);
  EXPECT_EQ(h.thickness_m, 0.003);
  // The tilt of the /1 normal (as /1 readers took it), the scene's (2, -1) degrees to rounding.
  EXPECT_LT((h.tilt_rad - Eigen::Vector2d(2.0, -1.0) * kDegToRad).norm(), 1e-15);
  const json& hj = v1.at("housing");
  EXPECT_EQ(h.port.n_phase, hj.at("n_phase").get<double>());
  EXPECT_EQ(h.port.n_group, hj.at("n_group").get<double>());
  EXPECT_EQ(h.window_width_m, 0.0065);
  EXPECT_EQ(h.window_height_m, 0.0055);
  EXPECT_EQ(h.port_material, "pmma");
  const json& mj = v1.at("medium");
  EXPECT_EQ(h.outside.n_phase, mj.at("n_phase").get<double>());
  EXPECT_EQ(h.outside.n_group, mj.at("n_group").get<double>());
  EXPECT_EQ(h.outside.absorption_per_m, mj.at("absorption_per_m").get<double>());
  EXPECT_EQ(h.outside_medium, "water");
  ASSERT_TRUE(h.conditions.has_value());
  EXPECT_NEAR(h.conditions->wavelength_m, 850e-9, 1e-20);
  EXPECT_EQ(h.conditions->temperature_c, 20.0);
  // The /1 file's indices are media.h's at its conditions (to rounding of the nm).
  const MediumOptics water = WaterOpticsRelativeToAir(850e-9, 20.0, 0.0);
  EXPECT_NEAR(h.outside.n_phase, water.n_phase, 1e-15);
  EXPECT_EQ(d.frames.size(), 1u);
  ASSERT_TRUE(d.frames[0].world_from_camera.has_value());
}

TEST(Formats, DatasetV1BareSensorStillReads) {
  const testing::TempDir tmp;
  const Dataset d =
      ReadDataset(DatasetDir(tmp, "dataset.json", ReadJson(Golden("dataset_v1_bare_air.json"))));
  EXPECT_FALSE(d.housing.present);
  EXPECT_EQ(d.housing.outside.n_phase, 1.0);
  EXPECT_EQ(d.housing.outside_medium, "air");
  EXPECT_TRUE(FlatPort(d.housing).bare());
}

TEST(Formats, DatasetV2HoldsTheHousingObject) {
  // Oracle: a /1 file rewritten as /2 around a Housing reads back to that Housing, bit for bit.
  const testing::TempDir tmp;
  json v2 = ReadJson(Golden("dataset_v1_tilted.json"));
  v2["format"] = kDatasetFormat;
  Housing h = testing::WaterHousing(0.0021, 0.0031, Eigen::Vector2d(0.0349, -0.0175));
  h.window_width_m = 0.0065;
  v2["housing"] = HousingToJson(h);
  const Dataset d = ReadDataset(DatasetDir(tmp, "dataset.json", v2));
  EXPECT_EQ(d.housing.tilt_rad, h.tilt_rad);
  EXPECT_EQ(d.housing.air_gap_m, h.air_gap_m);
  EXPECT_EQ(d.housing.port.n_group, h.port.n_group);
  EXPECT_EQ(d.housing.outside.n_group, h.outside.n_group);
  EXPECT_EQ(d.housing.window_width_m, 0.0065);
}

TEST(Formats, SequenceV1AndV2Read) {
  const testing::TempDir tmp;
  const Dataset d1 =
      ReadDataset(DatasetDir(tmp, "sequence.json", ReadJson(Golden("sequence_v1.json"))));
  EXPECT_EQ(d1.kind, "aquatof-sequence/1");
  EXPECT_TRUE(d1.housing.present);
  EXPECT_EQ(d1.housing.port_material, "custom");
  EXPECT_FALSE(d1.housing.conditions.has_value());
  EXPECT_EQ(d1.housing.tilt_rad, Eigen::Vector2d::Zero());
  const json given = ReadJson(Golden("sequence_v1.json"));
  EXPECT_EQ(d1.housing.port.n_phase, given.at("housing").at("n_phase").get<double>());
  EXPECT_EQ(d1.housing.outside.n_group, given.at("medium").at("n_group").get<double>());

  // /2: the housing object; its indices may be left to media.h at the recorded conditions.
  const testing::TempDir tmp2;
  json v2 = given;
  v2["format"] = kSequenceFormat;
  v2.erase("medium");
  v2["housing"] = {
      {"air_gap_m", 0.002},
      {"thickness_m", 0.003},
      {"normal_in_camera", {0, 0, 1}},
      {"material", "pmma"},
      {"outside", "water"},
      {"conditions", {{"wavelength_m", 850e-9}, {"temperature_c", 15.0}, {"salinity_psu", 35.0}}}};
  const Dataset d2 = ReadDataset(DatasetDir(tmp2, "sequence.json", v2));
  EXPECT_EQ(d2.housing.outside.n_phase, WaterOpticsRelativeToAir(850e-9, 15.0, 35.0).n_phase);
  EXPECT_EQ(d2.housing.port.n_group, PmmaOpticsRelativeToAir(850e-9, 15.0).n_group);
}

TEST(Formats, AMissingDatasetIsNotFoundAndAFileIsNotADirectory) {
  // Oracle: the message names what is wrong with the path the user typed.
  const testing::TempDir tmp;
  const std::string missing = ErrorOf([&] { ReadDataset(tmp.path() / "nowhere"); });
  EXPECT_NE(missing.find("nowhere: dataset not found"), std::string::npos) << missing;
  std::ofstream(tmp.path() / "file.txt") << "x";
  const std::string file = ErrorOf([&] { ReadDataset(tmp.path() / "file.txt"); });
  EXPECT_NE(file.find("file.txt: not a directory"), std::string::npos) << file;
}

TEST(Formats, MistypedDatasetValuesNameTheFileAndTheKeyPath) {
  const json v2 = [] {
    json j = ReadJson(Golden("dataset_v1_tilted.json"));
    j["format"] = kDatasetFormat;
    j["housing"] = HousingToJson(testing::WaterHousing());
    return j;
  }();
  auto error = [&](const std::function<void(json&)>& edit, const char* file = "dataset.json") {
    const testing::TempDir tmp;
    json j = v2;
    edit(j);
    const fs::path dir = DatasetDir(tmp, file, j);
    const std::string e = ErrorOf([&] { ReadDataset(dir); });
    const std::string prefix = (dir / file).string() + ": ";
    EXPECT_EQ(e.rfind(prefix, 0), 0u) << e;
    return e.substr(std::min(e.size(), prefix.size()));
  };
  EXPECT_EQ(error([](json& j) { j["frames"][0]["world_from_camera"]["rotation_xyzw"][2] = "0"; }),
            "frames.0.world_from_camera.rotation_xyzw.2: expected a number, got string");
  EXPECT_EQ(
      error([](json& j) { j["frames"][0]["world_from_camera"]["rotation_xyzw"] = "0 0 0 1"; }),
      "frames.0.world_from_camera.rotation_xyzw: expected a list of 4 numbers, got string");
  EXPECT_EQ(error([](json& j) { j["format"] = 2; }), "format: expected a string, got number");
  EXPECT_EQ(error([](json& j) { j["format"] = "aquatof-dataset/9"; }),
            "format: unsupported format 'aquatof-dataset/9' (expected aquatof-dataset/2 or "
            "aquatof-dataset/1)");
  EXPECT_EQ(error([](json& j) { j["housing"]["normal_in_camera"] = "up"; }),
            "housing.normal_in_camera: expected a list of 3 numbers, got string");
  EXPECT_EQ(error([](json& j) { j["sensor"]["width"] = 512.5; }),
            "sensor.width: expected an integer, got number");
  EXPECT_EQ(error([](json& j) { j["frames"][0]["depth"] = 0; }),
            "frames.0.depth: expected a string, got number");
  EXPECT_EQ(error([](json& j) { j["sensor"]["intrinsics"]["fx"] = nullptr; }),
            "sensor.intrinsics.fx: expected a number, got null");
  EXPECT_EQ(error(
                [](json& j) {
                  j = ReadJson(Golden("sequence_v1.json"));
                  j["housing"]["normal_in_camera"] = {0, "0", 1};
                },
                "sequence.json"),
            "housing.normal_in_camera.1: expected a number, got string");
  EXPECT_EQ(error(
                [](json& j) {
                  j = ReadJson(Golden("sequence_v1.json"));
                  j["depth_scale"] = "1000";
                },
                "sequence.json"),
            "depth_scale: expected a number, got string");
}

TEST(Formats, CalibrationV1StillReads) {
  const json v1 = ReadJson(Golden("calib_v1_refractive.json"));
  const Calibration c = ReadCalibration(Golden("calib_v1_refractive.json"), 512, 424);
  ASSERT_TRUE(c.housing.has_value());
  const json& h = v1.at("housing");
  EXPECT_EQ(c.housing->air_gap_m, h.at("air_gap_m").get<double>());
  EXPECT_EQ(c.housing->outside.n_phase, h.at("n_water").get<double>());
  EXPECT_EQ(c.housing->outside.n_group, h.at("n_water_group").get<double>());
  EXPECT_EQ(c.housing->port.n_phase, h.at("n_port").get<double>());
  EXPECT_EQ(c.housing->port.n_group, h.at("n_port_group").get<double>());
  const Eigen::Vector3d n(h.at("normal_in_camera")[0].get<double>(),
                          h.at("normal_in_camera")[1].get<double>(),
                          h.at("normal_in_camera")[2].get<double>());
  EXPECT_LT((PortNormal(c.housing->tilt_rad) - n).norm(), 1e-15);
  // The /1 top-level std of the housing becomes its sigma (degrees to radians), and writes back
  // to the same /1 keys.
  const json& sd = v1.at("std");
  ASSERT_TRUE(c.housing->sigma.air_gap_m.has_value());
  EXPECT_EQ(*c.housing->sigma.air_gap_m, sd.at("air_gap_m").get<double>());
  ASSERT_TRUE(c.housing->sigma.normal_rad.has_value());
  EXPECT_NEAR(*c.housing->sigma.normal_rad, sd.at("normal_deg").get<double>() * kDegToRad, 1e-18);
  EXPECT_FALSE(c.housing->sigma.thickness_m.has_value());
  const std::map<std::string, double> back = CalibrationStd(c);
  EXPECT_EQ(back.at("air_gap_m"), sd.at("air_gap_m").get<double>());
  EXPECT_NEAR(back.at("tilt_x_deg"), sd.at("tilt_x_deg").get<double>(), 1e-15);
  EXPECT_EQ(back.count("thickness_m"), 0u);

  const Calibration pinhole = ReadCalibration(Golden("calib_v1_pinhole.json"));
  EXPECT_EQ(pinhole.model, "pinhole");
  EXPECT_FALSE(pinhole.housing.has_value());
  EXPECT_EQ(pinhole.std.size(), 9u);  // OpenCV's std of the nine intrinsics
  EXPECT_EQ(pinhole.intrinsics.fx_px,
            ReadJson(Golden("calib_v1_pinhole.json")).at("intrinsics").at("fx").get<double>());
}

TEST(Formats, CalibrationV2RoundTripWithPerFieldStd) {
  // Oracle: the write-read round trip, bit for bit; the top-level std keeps the /1 keys.
  const testing::TempDir tmp;
  Calibration c = ReadCalibration(Golden("calib_v1_refractive.json"));
  c.housing->tilt_rad = Eigen::Vector2d(std::asin(0.0271), -std::asin(0.0163));
  c.housing->sigma.thickness_m = 1.0 / 7e4;
  c.housing->sigma.tilt_rad = Eigen::Vector2d(1e-3 / 3.0, 2e-3 / 7.0);
  c.std["fx"] = 0.1 / 3.0;
  WriteCalibration(tmp.path() / "c.json", c, false);
  const json j = ReadJson(tmp.path() / "c.json");
  EXPECT_EQ(j.at("format"), "aquatof-calibration/2");
  EXPECT_EQ(j.at("generator").at("name"), "aquatof");
  EXPECT_TRUE(j.at("generator").at("version").is_string());
  EXPECT_TRUE(j.at("generator").at("git_revision").is_string());
  for (const char* key : {"air_gap_m", "thickness_m", "normal_in_camera", "n_water"})
    EXPECT_TRUE(j.at("housing").contains(key)) << key;
  for (const char* key :
       {"air_gap_m", "tilt_x_deg", "tilt_y_deg", "normal_deg", "thickness_m", "fx"})
    EXPECT_TRUE(j.at("std").contains(key)) << key;
  EXPECT_EQ(j.at("std").at("tilt_x_deg").get<double>(), (1e-3 / 3.0) / kDegToRad);
  EXPECT_EQ(j.at("housing").at("std").at("thickness_m").get<double>(), 1.0 / 7e4);
  const Calibration back = ReadCalibration(tmp.path() / "c.json");
  EXPECT_EQ(back.housing->tilt_rad, c.housing->tilt_rad);
  EXPECT_EQ(back.housing->air_gap_m, c.housing->air_gap_m);
  EXPECT_EQ(back.housing->sigma.thickness_m, c.housing->sigma.thickness_m);
  EXPECT_EQ(*back.housing->sigma.tilt_rad, *c.housing->sigma.tilt_rad);
  EXPECT_EQ(back.housing->sigma.normal_rad, c.housing->sigma.normal_rad);
  EXPECT_EQ(back.std, c.std);
  EXPECT_EQ(CalibrationStd(back), CalibrationStd(c));
}

TEST(Formats, CalibrationImagesCountTheCornersLeftOut) {
  // A /2 file written before images[] had "outliers" and "unprojected" (golden, made at caccb59)
  // reads them as 0 with its other values; a new file round-trips them; a count above the
  // corners is bad input naming the image.
  const fs::path golden = Golden("calib_v2_refractive.json");
  const json old = ReadJson(golden);
  const Calibration c = ReadCalibration(golden, 512, 424);
  ASSERT_EQ(c.images.size(), old.at("images").size());
  for (std::size_t i = 0; i < c.images.size(); ++i) {
    const json& im = old.at("images")[i];
    EXPECT_FALSE(im.contains("outliers"));
    EXPECT_EQ(c.images[i].name, im.at("name").get<std::string>());
    EXPECT_EQ(c.images[i].rms_px, im.at("rms_px").get<double>());
    EXPECT_EQ(c.images[i].corners, im.at("corners").get<int>());
    EXPECT_EQ(c.images[i].outliers, 0);
    EXPECT_EQ(c.images[i].unprojected, 0);
  }
  EXPECT_EQ(c.rms_px, old.at("rms_px").get<double>());

  const testing::TempDir tmp;
  Calibration counted = c;
  counted.images[1].outliers = 3;
  counted.images[2].unprojected = 2;
  WriteCalibration(tmp.path() / "c.json", counted, false);
  const json j = ReadJson(tmp.path() / "c.json");
  EXPECT_EQ(j.at("images")[1].at("outliers"), 3);
  EXPECT_EQ(j.at("images")[0].at("unprojected"), 0);
  const Calibration back = ReadCalibration(tmp.path() / "c.json");
  for (std::size_t i = 0; i < back.images.size(); ++i) {
    EXPECT_EQ(back.images[i].outliers, counted.images[i].outliers);
    EXPECT_EQ(back.images[i].unprojected, counted.images[i].unprojected);
    EXPECT_EQ(back.images[i].rms_px, counted.images[i].rms_px);
  }

  json bad = j;
  bad["images"][1]["unprojected"] = 40;  // 3 + 40 of 42 corners
  testing::WriteText(tmp.path() / "bad.json", bad.dump());
  EXPECT_EQ(
      ErrorOf([&] { ReadCalibration(tmp.path() / "bad.json"); }),
      (tmp.path() / "bad.json").string() + ": images.1: outliers + unprojected exceed the corners");
  bad["images"][1]["unprojected"] = "2";
  testing::WriteText(tmp.path() / "bad.json", bad.dump());
  EXPECT_EQ(ErrorOf([&] { ReadCalibration(tmp.path() / "bad.json"); }),
            (tmp.path() / "bad.json").string() +
                ": images.1.unprojected: expected an integer, got string");
}

TEST(Formats, CalibrationIntrinsicsCovarianceAndMaskedCornersRoundTrip) {
  // Oracle: the values written (bit for bit through JSON's shortest round-trip doubles); a file
  // without the keys (the golden /2 file) reads neither; a malformed matrix names the key path.
  const testing::TempDir tmp;
  Calibration c = ReadCalibration(Golden("calib_v2_refractive.json"), 512, 424);
  EXPECT_FALSE(c.intrinsics_covariance.has_value());
  for (const CalibrationImageReport& im : c.images) EXPECT_EQ(im.masked, 0);
  Eigen::Matrix<double, kIntrinsicsBlockSize, kIntrinsicsBlockSize> m;
  for (int i = 0; i < kIntrinsicsBlockSize; ++i)
    for (int k = 0; k < kIntrinsicsBlockSize; ++k)
      m(i, k) = i == k ? 0.1 * (i + 1) : 0.001 * (i + k) / 3.0;
  c.intrinsics_covariance = m;
  c.images[1].masked = 5;
  WriteCalibration(tmp.path() / "c.json", c, false);
  const json j = ReadJson(tmp.path() / "c.json");
  EXPECT_EQ(j.at("intrinsics_covariance").size(), 9u);
  EXPECT_FALSE(j.at("images")[0].contains("masked"));  // written only when nonzero
  EXPECT_EQ(j.at("images")[1].at("masked"), 5);
  const Calibration back = ReadCalibration(tmp.path() / "c.json");
  ASSERT_TRUE(back.intrinsics_covariance.has_value());
  EXPECT_EQ(*back.intrinsics_covariance, m);
  EXPECT_EQ(back.images[1].masked, 5);
  EXPECT_EQ(back.images[0].masked, 0);

  json bad = j;
  bad["intrinsics_covariance"][2][5] = 1.0;  // [5][2] stays 0.007 / 3
  testing::WriteText(tmp.path() / "bad.json", bad.dump());
  EXPECT_EQ(ErrorOf([&] { ReadCalibration(tmp.path() / "bad.json"); }),
            (tmp.path() / "bad.json").string() +
                ": intrinsics_covariance.5: the covariance is not symmetric");
  bad = j;
  bad["intrinsics_covariance"].erase(8);
  testing::WriteText(tmp.path() / "bad.json", bad.dump());
  EXPECT_EQ(ErrorOf([&] { ReadCalibration(tmp.path() / "bad.json"); }),
            (tmp.path() / "bad.json").string() +
                ": intrinsics_covariance: expected 9 rows (fx, fy, cx, cy, k1, k2, p1, p2, k3)");
}

TEST(Formats, MistypedCalibrationValuesNameTheFileAndTheKeyPath) {
  const testing::TempDir tmp;
  const Calibration c = ReadCalibration(Golden("calib_v1_refractive.json"));
  WriteCalibration(tmp.path() / "v2.json", c, false);
  auto error = [&](const char* source, const std::function<void(json&)>& edit) {
    json j = ReadJson(source[0] == 'v' ? tmp.path() / source : Golden(source));
    edit(j);
    const fs::path f = tmp.path() / "bad.json";
    testing::WriteText(f, j.dump());
    const std::string e = ErrorOf([&] { ReadCalibration(f); });
    EXPECT_EQ(e.rfind(f.string() + ": ", 0), 0u) << e;
    return e.substr(std::min(e.size(), f.string().size() + 2));
  };
  for (const char* source : {"calib_v1_refractive.json", "v2.json"}) {
    EXPECT_EQ(error(source, [](json& j) { j["housing"]["normal_in_camera"] = "0, 0, 1"; }),
              "housing.normal_in_camera: expected a list of 3 numbers, got string");
    EXPECT_EQ(error(source, [](json& j) { j["housing"]["normal_in_camera"][0] = "0"; }),
              "housing.normal_in_camera.0: expected a number, got string");
    EXPECT_EQ(error(source, [](json& j) { j["format"] = 1; }),
              "format: expected a string, got number");
    EXPECT_EQ(error(source, [](json& j) { j["images"][0]["rms_px"] = "small"; }),
              "images.0.rms_px: expected a number, got string");
  }
}

}  // namespace
}  // namespace aquatof
