// JSON inputs with a value of the wrong type, as a new user's hand edit makes them: a string in a
// frame's rotation_xyzw or a number as the format of dataset.json, a string in calib.json's
// normal_in_camera, in sequence.json's housing, in a finished cell's cell.json. Oracle: the CLI
// contract of design.md: exit 2, one line on stderr naming the file and the key path, nothing
// written (no output directory, no staging leftovers, no summary).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "aquatof/core/calibration_file.h"
#include "aquatof/core/image_io.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::CommandResult;
using testing::ReadText;
using testing::WriteText;

class JsonInput : public ::testing::Test {
 protected:
  const fs::path& dir() const { return temp_.path(); }
  CommandResult Aquatof(const std::string& args) {
    return testing::RunAquatof(args, dir() / "logs");
  }

  // A one-frame ideal render of the wall scene, rendered once per test process.
  fs::path Dataset() {
    const fs::path data = dir() / "data";
    if (!fs::exists(data)) {
      WriteText(dir() / "scene.yaml", testing::kWallScene);
      const CommandResult r = Aquatof("render '" + (dir() / "scene.yaml").string() + "' --out '" +
                                      data.string() + "' --ideal");
      EXPECT_EQ(r.exit_code, 0) << r.err;
    }
    return data;
  }

  // Rewrites `file` with `edit` applied to its JSON.
  static void Edit(const fs::path& file, const std::function<void(json&)>& edit) {
    json j = json::parse(ReadText(file));
    edit(j);
    WriteText(file, j.dump(2));
  }

  // Exit 2, exactly "aquatof: error: FILE: KEY_PATH: ..." on one line, `out` not created and no
  // hidden staging sibling of it left.
  static void ExpectBadInput(const CommandResult& r, const fs::path& file,
                             const std::string& key_path_and_message, const fs::path& out) {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err, "aquatof: error: " + file.string() + ": " + key_path_and_message + "\n");
    EXPECT_EQ(r.err.find("json.exception"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
    std::string staging = out.filename().string();
    staging.insert(staging.begin(), '.');  // StagedDirectory's hidden sibling
    for (const auto& e : fs::directory_iterator(out.parent_path()))
      EXPECT_NE(e.path().filename().string().rfind(staging, 0), 0u) << "left behind: " << e.path();
  }

 private:
  testing::TempDir temp_;
};

TEST_F(JsonInput, DatasetJsonValuesOfTheWrongType) {
  const fs::path data = Dataset();
  const fs::path meta = data / "dataset.json";
  const std::string original = ReadText(meta);
  const fs::path out = dir() / "rec";
  auto reconstruct = [&] {
    return Aquatof("reconstruct '" + data.string() + "' --pipeline raw --out '" + out.string() +
                   "'");
  };
  Edit(meta, [](json& j) { j["frames"][0]["world_from_camera"]["rotation_xyzw"][1] = "0"; });
  ExpectBadInput(reconstruct(), meta,
                 "frames.0.world_from_camera.rotation_xyzw.1: expected a number, got string", out);
  WriteText(meta, original);
  Edit(meta, [](json& j) { j["format"] = 1; });
  ExpectBadInput(reconstruct(), meta, "format: expected a string, got number", out);
  WriteText(meta, original);
  Edit(meta, [](json& j) { j["housing"]["tilt_rad"] = "0 0"; });
  ExpectBadInput(reconstruct(), meta, "housing.tilt_rad: expected a list of 2 numbers, got string",
                 out);
  // The same file is what `calibrate` and `score --truth` read.
  WriteText(meta, original);
  Edit(meta, [](json& j) { j["depth_scale"] = "1000"; });
  ExpectBadInput(Aquatof("calibrate '" + data.string() + "' --model pinhole --out '" +
                         (dir() / "c.json").string() + "'"),
                 meta, "depth_scale: expected a number, got string", dir() / "c.json");
  // And the unchanged file reconstructs.
  WriteText(meta, original);
  const CommandResult ok = reconstruct();
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
}

TEST_F(JsonInput, CalibJsonValuesOfTheWrongType) {
  const fs::path data = Dataset();
  const fs::path golden =
      fs::path(AQUATOF_SOURCE_DIR) / "tests" / "core" / "data" / "calib_v1_refractive.json";
  const fs::path v1 = dir() / "calib_v1.json", v2 = dir() / "calib_v2.json";
  WriteText(v1, ReadText(golden));
  WriteCalibration(v2, ReadCalibration(golden), false);  // the same calibration as /2
  const fs::path out = dir() / "rec";
  for (const fs::path& calib : {v1, v2}) {
    const std::string original = ReadText(calib);
    auto reconstruct = [&] {
      return Aquatof("reconstruct '" + data.string() + "' --pipeline exact --calib '" +
                     calib.string() + "' --out '" + out.string() + "'");
    };
    Edit(calib, [](json& j) { j["housing"]["normal_in_camera"] = "0, 0, 1"; });
    ExpectBadInput(reconstruct(), calib,
                   "housing.normal_in_camera: expected a list of 3 numbers, got string", out);
    WriteText(calib, original);
    Edit(calib, [](json& j) { j["housing"]["normal_in_camera"][2] = "1"; });
    ExpectBadInput(reconstruct(), calib,
                   "housing.normal_in_camera.2: expected a number, got string", out);
    WriteText(calib, original);
    Edit(calib, [](json& j) { j["intrinsics"]["fx"] = "365.4"; });
    ExpectBadInput(reconstruct(), calib, "intrinsics.fx: expected a number, got string", out);
    WriteText(calib, original);
    const CommandResult ok = reconstruct();
    EXPECT_EQ(ok.exit_code, 0) << ok.err;
    fs::remove_all(out);
  }
}

TEST_F(JsonInput, SequenceJsonValuesOfTheWrongType) {
  // A TUM-style sequence (core/dataset.h): depth.txt, a depth PNG, sequence.json.
  const fs::path seq = dir() / "seq";
  fs::create_directories(seq / "depth");
  ImageU16 blank;
  blank.width = 512;
  blank.height = 424;
  blank.pixels.assign(512 * 424, 0);
  WritePng16(seq / "depth" / "000000.png", blank);
  WriteText(seq / "depth.txt", "0.0 depth/000000.png\n");
  const fs::path meta = seq / "sequence.json";
  WriteText(meta, ReadText(fs::path(AQUATOF_SOURCE_DIR) / "tests" / "core" / "data" /
                           "sequence_v1.json"));
  Edit(meta, [](json& j) { j["housing"]["normal_in_camera"][0] = "0"; });
  const fs::path out = dir() / "rec";
  ExpectBadInput(
      Aquatof("reconstruct '" + seq.string() + "' --pipeline raw --out '" + out.string() + "'"),
      meta, "housing.normal_in_camera.0: expected a number, got string", out);
  Edit(meta, [](json& j) {
    j["format"] = "aquatof-sequence/2";
    j["housing"] = {{"present", "yes"}};
  });
  ExpectBadInput(
      Aquatof("reconstruct '" + seq.string() + "' --pipeline raw --out '" + out.string() + "'"),
      meta, "housing.present: expected true or false, got string", out);
}

TEST_F(JsonInput, CellJsonValuesOfTheWrongType) {
  WriteText(dir() / "scene.yaml", testing::kWallScene);
  WriteText(dir() / "exp.yaml",
            "format: aquatof-experiment/1\nname: tiny\nscene: scene.yaml\nseed: 7\n"
            "render: {frames: 1, ideal: true}\n"
            "grid:\n  - key: objects.0.pose.translation_m\n    name: distance_m\n"
            "    values: [[0, 0, 0.5]]\n");
  const fs::path results = dir() / "results";
  const std::string sweep =
      "sweep '" + (dir() / "exp.yaml").string() + "' --out '" + results.string() + "'";
  const CommandResult r = Aquatof(sweep);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path cell = results / "cells" / "cell_0000" / "cell.json";
  const fs::path summary = results / "summary.csv";
  const std::string original = ReadText(cell);
  fs::remove(summary);
  Edit(cell, [](json& j) { j["frames"]["valid_fraction"] = "all"; });
  ExpectBadInput(Aquatof(sweep + " --collect"), cell,
                 "frames.valid_fraction: expected a number, got string", summary);
  WriteText(cell, original);
  Edit(cell, [](json& j) { j["format"] = 1; });
  ExpectBadInput(Aquatof(sweep + " --collect"), cell, "format: expected a string, got number",
                 summary);
  WriteText(cell, original);
  const CommandResult ok = Aquatof(sweep + " --collect");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_TRUE(fs::exists(summary));
  // A folder without a finished cell (a wrong --out, or a sweep that never ran) is bad input,
  // and nothing is written into it.
  const fs::path empty = dir() / "empty";
  fs::create_directories(empty);
  const std::string collect_empty =
      "sweep '" + (dir() / "exp.yaml").string() + "' --out '" + empty.string() + "' --collect";
  ExpectBadInput(Aquatof(collect_empty), empty,
                 "--collect: no finished cell to collect (run the sweep into this directory first)",
                 empty / "summary.csv");
  EXPECT_TRUE(fs::is_empty(empty));
}

}  // namespace
}  // namespace aquatof
