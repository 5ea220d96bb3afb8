// End-to-end tests of the `aquatof` binary (design.md, "CLI" and "Dataset directory"): exit
// codes, one-line error messages naming file, line and key, no output left behind on bad input,
// the dataset layout, and determinism. Oracles: the contracts of design.md; for the depth values,
// the closed form of a wall at 0.5 m behind the default housing (the group path); for
// determinism, the bytes of another run.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "aquatof/core/config.h"
#include "aquatof/core/image_io.h"
#include "aquatof/core/mesh.h"
#include "common/test_util.h"

extern char** environ;

namespace aquatof {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using testing::ReadText;
using testing::WriteText;

// Every file and directory below `root`, as paths relative to it.
std::set<std::string> Listing(const fs::path& root) {
  std::set<std::string> out;
  for (const auto& entry : fs::recursive_directory_iterator(root))
    out.insert(fs::relative(entry.path(), root).string());
  return out;
}

// Lines that are neither empty nor '#' comments.
std::vector<std::string> DataLines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream s(text);
  for (std::string line; std::getline(s, line);)
    if (!line.empty() && line[0] != '#') out.push_back(line);
  return out;
}

using RunResult = testing::CommandResult;

using testing::kWallScene;  // the pool wall 0.5 m away under water, default housing

// Each test gets a fresh directory under the system temporary directory, removed at the end.
class Cli : public ::testing::Test {
 protected:
  void SetUp() override { fs::create_directories(dir() / "logs"); }

  const fs::path& dir() const { return temp_dir_.path(); }
  fs::path out() const { return dir() / "out"; }

  fs::path WriteScene(const std::string& text, const std::string& name = "scene.yaml") {
    const fs::path path = dir() / name;
    WriteText(path, text);
    return path;
  }

  // Runs the binary with `args` (already quoted where needed), capturing stdout and stderr.
  RunResult Aquatof(const std::string& args) { return testing::RunAquatof(args, dir() / "logs"); }

  RunResult Render(const fs::path& scene, const std::string& more) {
    return Aquatof("render '" + scene.string() + "' --out '" + out().string() + "' " + more);
  }

  // The bad-input contract: exit code 2, exactly one line on stderr, and neither the output
  // directory nor a hidden staging (or trash) sibling of it left behind.
  void ExpectBadInput(const RunResult& r, bool out_may_exist = false) {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.back(), '\n') << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("aquatof: error: ", 0), 0u) << r.err;
    if (!out_may_exist) {
      EXPECT_FALSE(fs::exists(out())) << r.err;
    }
    for (const auto& entry : fs::directory_iterator(dir())) {
      const std::string name = entry.path().filename().string();
      EXPECT_NE(name.rfind(".out.", 0), 0u) << "left behind: " << name;
    }
  }

  // The one line of stderr without its newline.
  static std::string Line(const RunResult& r) {
    return r.err.empty() ? r.err : r.err.substr(0, r.err.size() - 1);
  }

 private:
  testing::TempDir temp_dir_;
};

// --- Bad input ---------------------------------------------------------------------------------

TEST_F(Cli, MissingSceneFile) {
  const fs::path missing = dir() / "missing.yaml";
  const RunResult r = Render(missing, "--frames 1");
  ExpectBadInput(r);
  EXPECT_EQ(Line(r), "aquatof: error: " + missing.string() + ": scene file not found");
}

TEST_F(Cli, MalformedYaml) {
  // Oracle: the stray ']' is on line 4.
  const fs::path scene = WriteScene(
      "format: aquatof-scene/1\n"
      "objects:\n"
      "  - asset: builtin:pool_wall\n"
      "    pose: {translation_m: [0, 0, 0.5]]\n");
  const RunResult r = Render(scene, "--frames 1");
  ExpectBadInput(r);
  EXPECT_EQ(Line(r).rfind("aquatof: error: " + scene.string() + ":4: malformed YAML", 0), 0u)
      << r.err;
}

TEST_F(Cli, UnknownKey) {
  const fs::path scene = WriteScene(
      "format: aquatof-scene/1\n"
      "housing:\n"
      "  port: {material: pmma, thicknes_m: 0.003}\n"
      "objects:\n"
      "  - asset: builtin:pool_wall\n");
  const RunResult r = Render(scene, "--frames 1");
  ExpectBadInput(r);
  EXPECT_EQ(Line(r),
            "aquatof: error: " + scene.string() + ":3: housing.port.thicknes_m: unknown key");
}

TEST_F(Cli, UnknownKeyFromAnOverride) {
  const fs::path scene = WriteScene(kWallScene);
  const RunResult r = Render(scene, "--frames 1 --set render.sed=3");
  ExpectBadInput(r);
  EXPECT_EQ(Line(r), "aquatof: error: --set render.sed: unknown key");
}

TEST_F(Cli, MalformedOverride) {
  const fs::path scene = WriteScene(kWallScene);
  const RunResult r = Render(scene, "--frames 1 --set noequals");
  ExpectBadInput(r);
  EXPECT_EQ(Line(r), "aquatof: error: --set noequals: expected key.path=value");
}

TEST_F(Cli, NegativeThickness) {
  const fs::path scene = WriteScene(
      "format: aquatof-scene/1\n"
      "housing:\n"
      "  air_gap_m: 0.002\n"
      "  port: {material: pmma, thickness_m: -0.003}\n"
      "objects:\n"
      "  - asset: builtin:pool_wall\n");
  const RunResult r = Render(scene, "--frames 1");
  ExpectBadInput(r);
  EXPECT_EQ(Line(r), "aquatof: error: " + scene.string() +
                         ":4: housing.port.thickness_m: value -0.003 must be in [0, 0.2]");
}

TEST_F(Cli, RefractiveIndexBelowOne) {
  const fs::path scene = WriteScene(
      "format: aquatof-scene/1\n"
      "medium:\n"
      "  kind: water\n"
      "  n_phase: 0.95\n"
      "objects:\n"
      "  - asset: builtin:pool_wall\n");
  const RunResult r = Render(scene, "--frames 1");
  ExpectBadInput(r);
  EXPECT_EQ(Line(r),
            "aquatof: error: " + scene.string() +
                ":4: medium.n_phase: refractive index must be in [1, 5] (relative to air)");
}

TEST_F(Cli, UnreadableGltfAsset) {
  WriteText(dir() / "broken.gltf", "this is not glTF {{{\n");
  const fs::path scene = WriteScene(
      "format: aquatof-scene/1\n"
      "objects:\n"
      "  - asset: broken.gltf\n");
  const RunResult r = Render(scene, "--frames 1");
  ExpectBadInput(r);
  // The scene file, the line and key of the entry, and the asset file.
  const std::string line = Line(r);
  EXPECT_EQ(line.rfind("aquatof: error: " + scene.string() + ":3: objects.0.asset: ", 0), 0u)
      << line;
  EXPECT_NE(line.find("broken.gltf"), std::string::npos) << line;
}

TEST_F(Cli, GltfBufferOutsideTheSceneDirectory) {
  // The scene lives in dir/scene/; the buffer file exists, one level up.
  WriteText(dir() / "outside.bin", std::string(36, '\0'));
  WriteText(dir() / "scene" / "asset.gltf",
            R"({"asset": {"version": "2.0"},
                "buffers": [{"uri": "../outside.bin", "byteLength": 36}],
                "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}],
                "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                               "min": [0, 0, 0], "max": [1, 1, 0]}],
                "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
                "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0})");
  const fs::path scene = WriteScene(
      "format: aquatof-scene/1\n"
      "objects:\n"
      "  - asset: asset.gltf\n",
      "scene/scene.yaml");
  const RunResult r = Render(scene, "--frames 1");
  ExpectBadInput(r);
  const std::string line = Line(r);
  EXPECT_EQ(line.rfind("aquatof: error: " + scene.string() + ":3: objects.0.asset: ", 0), 0u)
      << line;
  EXPECT_NE(line.find("asset.gltf: buffers[0].uri: "), std::string::npos) << line;
  EXPECT_NE(line.find("../outside.bin"), std::string::npos) << line;
}

TEST_F(Cli, ExistingOutputDirectoryIsLeftUntouched) {
  fs::create_directories(out());
  WriteText(out() / "precious.txt", "keep me\n");
  const std::set<std::string> before = Listing(out());
  const fs::path scene = WriteScene(kWallScene);
  const RunResult r = Render(scene, "--frames 1 --ideal");
  ExpectBadInput(r, /*out_may_exist=*/true);
  EXPECT_EQ(Line(r),
            "aquatof: error: " + out().string() + ": already exists; use --force to overwrite");
  EXPECT_EQ(Listing(out()), before);
  EXPECT_EQ(ReadText(out() / "precious.txt"), "keep me\n");
}

TEST_F(Cli, BadOptionValue) {
  const fs::path scene = WriteScene(kWallScene);
  const RunResult r = Render(scene, "--frames 0");
  ExpectBadInput(r);
  EXPECT_NE(Line(r).find("--frames"), std::string::npos) << r.err;
}

TEST_F(Cli, UnknownSubcommand) {
  const RunResult r = Aquatof("frobnicate --out '" + out().string() + "'");
  ExpectBadInput(r);
  // The message must name what was wrong: the word that is not a subcommand.
  EXPECT_NE(Line(r).find("frobnicate"), std::string::npos) << r.err;
}

// --- Successful runs ---------------------------------------------------------------------------

TEST_F(Cli, RenderWritesTheDocumentedLayout) {
  const fs::path scene = WriteScene(kWallScene);
  const RunResult r = Render(scene, "--frames 2 --ideal");
  ASSERT_EQ(r.exit_code, 0) << r.err;

  // Exactly design.md's layout, nothing else (no raw/ without --raw, no temporary files).
  const std::set<std::string> expected = {"dataset.json",
                                          "depth",
                                          "depth/000000.png",
                                          "depth/000001.png",
                                          "ir",
                                          "ir/000000.png",
                                          "ir/000001.png",
                                          "exr",
                                          "exr/000000.exr",
                                          "exr/000001.exr",
                                          "groundtruth.txt",
                                          "depth.txt",
                                          "truth.ply",
                                          "scene.yaml",
                                          "rgb",
                                          "rgb/000000.png",
                                          "rgb/000001.png",
                                          "rgb.txt",
                                          "associations.txt"};
  EXPECT_EQ(Listing(out()), expected);
  for (const auto& entry : fs::directory_iterator(dir()))
    EXPECT_NE(entry.path().filename().string().rfind(".out.", 0), 0u) << entry.path();

  const Json j = Json::parse(ReadText(out() / "dataset.json"));
  EXPECT_EQ(j.at("format"), "aquatof-dataset/2");
  EXPECT_EQ(j.at("seed"), 1);  // render.seed's default
  EXPECT_TRUE(j.at("generator").at("git_revision").is_string());
  EXPECT_FALSE(j.at("generator").at("git_revision").get<std::string>().empty());
  const Json& k = j.at("sensor").at("intrinsics");
  EXPECT_DOUBLE_EQ(k.at("fx").get<double>(), 365.4);
  EXPECT_DOUBLE_EQ(k.at("fy").get<double>(), 365.4);
  EXPECT_DOUBLE_EQ(k.at("cx").get<double>(), 260.4);
  EXPECT_DOUBLE_EQ(k.at("cy").get<double>(), 205.1);
  for (const char* key : {"k1", "k2", "p1", "p2", "k3"}) EXPECT_TRUE(k.at(key).is_number()) << key;
  // No tilt: the port normal is the optical axis.
  EXPECT_EQ(j.at("housing").at("normal_in_camera").get<std::vector<double>>(),
            (std::vector<double>{0, 0, 1}));
  EXPECT_DOUBLE_EQ(j.at("housing").at("air_gap_m").get<double>(), 0.002);
  EXPECT_DOUBLE_EQ(j.at("housing").at("thickness_m").get<double>(), 0.003);
  EXPECT_TRUE(j.at("housing").at("n_phase").is_number());
  EXPECT_TRUE(j.at("housing").at("n_group").is_number());
  // The tilt in radians (degrees exist only in scene files), and the conditions of the indices.
  EXPECT_EQ(j.at("housing").at("tilt_rad").get<std::vector<double>>(), (std::vector<double>{0, 0}));
  EXPECT_FALSE(j.at("housing").contains("tilt_deg"));
  EXPECT_EQ(j.at("housing").at("conditions").at("temperature_c").get<double>(), 20.0);
  // physics.md section 7: water at 850 nm, 20 C, relative to air.
  const Json& water = j.at("water");
  EXPECT_NEAR(water.at("n_phase").get<double>(), 1.32777 / 1.00027, 3e-5);
  EXPECT_NEAR(water.at("n_group").get<double>(), 1.3416 / 1.00028, 2e-4);
  EXPECT_NEAR(water.at("absorption_per_m").get<double>(), 4.199 - 2 * 0.015, 0.01);
  EXPECT_DOUBLE_EQ(water.at("scattering_per_m").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(water.at("temperature_c").get<double>(), 20.0);
  EXPECT_DOUBLE_EQ(water.at("salinity_psu").get<double>(), 0.0);
  EXPECT_EQ(j.at("modulation_hz").get<std::vector<double>>(),
            (std::vector<double>{80e6, 16e6, 120e6}));
  EXPECT_EQ(j.at("depth_scale").get<double>(), 1000.0);
  ASSERT_EQ(j.at("frames").size(), 2u);
  for (int i = 0; i < 2; ++i) {
    const Json& f = j.at("frames").at(static_cast<std::size_t>(i));
    const std::string name = "00000" + std::to_string(i);
    EXPECT_EQ(f.at("depth"), "depth/" + name + ".png");
    EXPECT_EQ(f.at("ir"), "ir/" + name + ".png");
    EXPECT_EQ(f.at("exr"), "exr/" + name + ".exr");
    EXPECT_DOUBLE_EQ(f.at("timestamp_s").get<double>(), i / 30.0);  // frame / fps
  }

  // groundtruth.txt: one TUM line per frame; the static identity pose.
  const std::vector<std::string> poses = DataLines(ReadText(out() / "groundtruth.txt"));
  ASSERT_EQ(poses.size(), 2u);
  for (const std::string& line : poses) {
    std::istringstream s(line);
    std::vector<double> v;
    for (double x; s >> x;) v.push_back(x);
    ASSERT_EQ(v.size(), 8u) << line;
    EXPECT_EQ(std::vector<double>(v.begin() + 1, v.end()),
              (std::vector<double>{0, 0, 0, 0, 0, 0, 1}))
        << line;
  }
  const std::vector<std::string> depth_list = DataLines(ReadText(out() / "depth.txt"));
  ASSERT_EQ(depth_list.size(), 2u);
  EXPECT_EQ(depth_list[0], "0.000000 depth/000000.png");
  EXPECT_EQ(depth_list[1], "0.033333 depth/000001.png");

  // The effective scene is a scene document.
  ConfigDocument doc = ConfigDocument::Parse(ReadText(out() / "scene.yaml"), "scene.yaml");
  EXPECT_EQ(doc.Root().Child("format").AsString(), "aquatof-scene/1");

  // truth.ply: the pool wall (6912 triangles, scenes/README.md) in the world frame, at z = 0.5.
  const TriangleMesh truth = ReadPly(out() / "truth.ply");
  EXPECT_EQ(truth.triangles.size(), 6912u);
  for (const Eigen::Vector3d& p : truth.vertices) ASSERT_NEAR(p.z(), 0.5, 1e-9);

  // Images: 512 x 424; the PNG is the EXR depth in millimetres (no quantisation with --ideal);
  // every true hit lies on the wall plane z = 0.5 (identity camera pose).
  const ImageU16 depth = ReadPng16(out() / "depth" / "000000.png");
  const ImageU16 ir = ReadPng16(out() / "ir" / "000000.png");
  const ExrImage exr = ReadExr(out() / "exr" / "000000.exr");
  ASSERT_EQ(depth.width, 512);
  ASSERT_EQ(depth.height, 424);
  EXPECT_EQ(ir.width, 512);
  EXPECT_EQ(ir.height, 424);
  ASSERT_EQ(exr.width, 512);
  ASSERT_EQ(exr.height, 424);
  for (const char* name : {"depth", "amplitude", "true_x", "true_y", "true_z", "invalid_reason"})
    ASSERT_NE(exr.Find(name), nullptr) << name;
  const std::vector<float>& z = exr.Find("depth")->pixels;
  const std::vector<float>& true_z = exr.Find("true_z")->pixels;
  int mismatches = 0, off_plane = 0, valid = 0;
  for (std::size_t i = 0; i < z.size(); ++i) {
    const double mm = std::round(static_cast<double>(z[i]) * 1000.0);
    if (static_cast<double>(depth.pixels[i]) != mm) ++mismatches;
    if (true_z[i] != 0 && std::abs(static_cast<double>(true_z[i]) - 0.5) > 1e-5) ++off_plane;
    valid += depth.pixels[i] > 0;
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_EQ(off_plane, 0);
  EXPECT_GT(valid, 512 * 424 / 2);
  // Centre pixel: the device reports the group path as if it were in air, 2 mm of air +
  // 3 mm PMMA (n_g 1.496) + 495 mm water (n_g 1.3412) = 0.6704 m (the ray is within 1.3 deg of
  // the axis, a 0.03 % longer path).
  const int centre = 212 * 512 + 256;
  EXPECT_NEAR(depth.pixels[centre], 1000.0 * (0.002 + 0.003 * 1.496 + 0.495 * 1.3412), 2.0);
  EXPECT_NEAR(static_cast<double>(true_z[centre]), 0.5, 1e-5);

  EXPECT_NE(r.out.find("valid pixels"), std::string::npos) << r.out;
}

TEST_F(Cli, ForceReplacesAnExistingDirectory) {
  fs::create_directories(out());
  WriteText(out() / "old.txt", "old\n");
  const fs::path scene = WriteScene(kWallScene);
  const RunResult r = Render(scene, "--frames 1 --ideal --force");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(fs::exists(out() / "old.txt"));
  EXPECT_TRUE(fs::is_regular_file(out() / "dataset.json"));
  EXPECT_TRUE(fs::is_regular_file(out() / "depth" / "000000.png"));
  for (const auto& entry : fs::directory_iterator(dir()))
    EXPECT_NE(entry.path().filename().string().rfind(".out.", 0), 0u) << entry.path();
}

TEST_F(Cli, RawAddsTheCorrelationSamples) {
  const fs::path scene = WriteScene(kWallScene);
  const RunResult r = Render(scene, "--frames 1 --ideal --raw");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::is_regular_file(out() / "raw" / "000000.exr"));
  const ExrImage raw = ReadExr(out() / "raw" / "000000.exr");
  EXPECT_EQ(raw.width, 512);
  EXPECT_EQ(raw.height, 424);
  std::vector<std::string> names;
  for (const ExrChannel& c : raw.channels) names.push_back(c.name);
  EXPECT_EQ(names, (std::vector<std::string>{"c80_0", "c80_1", "c80_2", "c16_0", "c16_1", "c16_2",
                                             "c120_0", "c120_1", "c120_2"}));
  const Json j = Json::parse(ReadText(out() / "dataset.json"));
  EXPECT_EQ(j.at("frames").at(0).at("raw"), "raw/000000.exr");
}

// The descattering's bad input (recon/descatter.h): a backscatter reference from other water,
// or one without raw correlations, is exit 2 with one line naming the reference's dataset.json
// and the key, and no output directory. (--ideal renders: the check reads dataset.json only.)
TEST_F(Cli, BackscatterReferenceFromOtherWaterOrWithoutRawIsBadInput) {
  const fs::path scene = WriteScene(kWallScene);
  const fs::path data = dir() / "data", other = dir() / "other", no_raw = dir() / "no_raw";
  auto render = [&](const fs::path& to, const std::string& more) {
    const RunResult r = Aquatof("render '" + scene.string() + "' --out '" + to.string() +
                                "' --frames 1 --ideal " + more);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  };
  render(data, "--raw");
  render(other, "--raw --set medium.scattering_per_m=0.3");
  render(no_raw, "");
  auto reconstruct = [&](const fs::path& reference) {
    return Aquatof("reconstruct '" + data.string() + "' --pipeline exact --backscatter '" +
                   reference.string() + "' --out '" + out().string() + "'");
  };
  const RunResult r1 = reconstruct(other);
  ExpectBadInput(r1);
  EXPECT_EQ(Line(r1).rfind("aquatof: error: " + (other / "dataset.json").string() +
                               ": medium.scattering_per_m: differs from ",
                           0),
            0u)
      << r1.err;
  const RunResult r2 = reconstruct(no_raw);
  ExpectBadInput(r2);
  EXPECT_NE(Line(r2).find((no_raw / "dataset.json").string() + ": frames.0.raw: "),
            std::string::npos)
      << r2.err;
}

TEST_F(Cli, ThreadCountDoesNotChangeTheOutput) {
  // Oracle: conventions.md section 5, counter-based randomness; with noise on, two runs with
  // different thread counts must produce byte-identical datasets.
  const fs::path scene = WriteScene(kWallScene);
  const fs::path a = dir() / "a", b = dir() / "b";
  const std::string common = "--frames 2 --set render.samples_per_pixel=1";
  const RunResult ra = Aquatof("render '" + scene.string() + "' --out '" + a.string() + "' " +
                               common + " --threads 1");
  ASSERT_EQ(ra.exit_code, 0) << ra.err;
  const RunResult rb = Aquatof("render '" + scene.string() + "' --out '" + b.string() + "' " +
                               common + " --threads 2");
  ASSERT_EQ(rb.exit_code, 0) << rb.err;
  const std::set<std::string> files = Listing(a);
  ASSERT_EQ(files, Listing(b));
  ASSERT_TRUE(files.count("depth/000001.png"));
  for (const std::string& f : files) {
    if (fs::is_directory(a / f)) continue;
    EXPECT_TRUE(ReadText(a / f) == ReadText(b / f)) << f << " differs";
  }
  const Json j = Json::parse(ReadText(a / "dataset.json"));
  EXPECT_EQ(j.at("render").at("noise"), true);
}

TEST_F(Cli, SeedChangesTheNoise) {
  const fs::path scene = WriteScene(kWallScene);
  const fs::path a = dir() / "a", b = dir() / "b";
  const std::string common = "--frames 1 --set render.samples_per_pixel=1";
  ASSERT_EQ(
      Aquatof("render '" + scene.string() + "' --out '" + a.string() + "' " + common + " --seed 5")
          .exit_code,
      0);
  ASSERT_EQ(
      Aquatof("render '" + scene.string() + "' --out '" + b.string() + "' " + common + " --seed 6")
          .exit_code,
      0);
  EXPECT_EQ(Json::parse(ReadText(a / "dataset.json")).at("seed"), 5);
  EXPECT_EQ(Json::parse(ReadText(b / "dataset.json")).at("seed"), 6);
  EXPECT_FALSE(ReadText(a / "depth" / "000000.png") == ReadText(b / "depth" / "000000.png"));
}

// The first hidden staging sibling of `out` in `parent` that holds a first frame, if any.
std::optional<fs::path> StagingWithAFrame(const fs::path& parent) {
  for (const auto& entry : fs::directory_iterator(parent)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(".out.staging-", 0) == 0 && fs::exists(entry.path() / "depth" / "000000.png"))
      return entry.path();
  }
  return std::nullopt;
}

TEST_F(Cli, AKilledRenderShowsNothingAndTheNextRunRemovesItsStagingDirectory) {
  // Oracle: design.md's "written to a temporary sibling and renamed when complete" and fs.h's
  // rule for abandoned staging directories (this host, owner provably gone).
  const fs::path scene = fs::path(AQUATOF_SOURCE_DIR) / "scenes" / "pool_wall.yaml";
  const std::string binary = AQUATOF_BINARY, out_arg = out().string();
  const char* argv[] = {binary.c_str(), "render", scene.c_str(), "--out", out_arg.c_str(),
                        "--frames",     "1000",   "--threads",   "1",     nullptr};
  posix_spawn_file_actions_t quiet;
  posix_spawn_file_actions_init(&quiet);
  posix_spawn_file_actions_addopen(&quiet, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&quiet, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, argv[0], &quiet, nullptr, const_cast<char**>(argv), environ), 0);
  posix_spawn_file_actions_destroy(&quiet);
  // Kill it once it has written a frame (the deadline only guards against a hang).
  std::optional<fs::path> staging;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  while (!(staging = StagingWithAFrame(dir())) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  kill(pid, SIGKILL);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(staging) << "the render wrote no frame";
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "it finished first";
  EXPECT_FALSE(fs::exists(out())) << "a partial dataset under the final name";
  ASSERT_TRUE(fs::is_directory(*staging)) << "a killed process cannot clean up";
  EXPECT_NE(ReadText(*staging / ".aquatof-staging-owner").find("pid " + std::to_string(pid)),
            std::string::npos);

  const RunResult r = Render(WriteScene(kWallScene), "--frames 2 --ideal");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(fs::exists(*staging)) << "the abandoned staging directory is still there";
  for (const auto& entry : fs::directory_iterator(dir()))
    EXPECT_NE(entry.path().filename().string().rfind(".out.", 0), 0u) << entry.path();
  EXPECT_EQ(Json::parse(ReadText(out() / "dataset.json")).at("frames").size(), 2u);
  EXPECT_TRUE(fs::is_regular_file(out() / "depth" / "000001.png"));
  EXPECT_FALSE(fs::exists(out() / ".aquatof-staging-owner"));
}

// The demo is experiment E2 at demo size: the table of the stages, the results and
// figures where it says. Oracle: the demo's contract, and the physics of the stages: the raw
// pipeline keeps the water's ~1.34x range scale (tens of mm of bias at 0.5 m), exact removes it.
// Oracle: the wall at 0.3 m under water reads about 0.3 x 1.34 = 0.40 m reported Z, below the
// device's 0.5 m: every pixel is too near. The render succeeds (exit 0) and says so once, on
// stderr, with the cause; the summary gives the breakdown.
TEST_F(Cli, RenderWithNothingValidWarnsAndSucceeds) {
  std::string text = kWallScene;
  text.replace(text.find("[0, 0, 0.5]"), 11, "[0, 0, 0.3]");
  const fs::path scene = WriteScene(text);
  const RunResult r = Render(scene, "--frames 1 --ideal");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\n  invalid pixels:    100.0 % too near\n"), std::string::npos) << r.out;
  EXPECT_EQ(r.err,
            "render: frame 1/1\n"
            "aquatof: warning: only 0.00 % of the pixels are valid; most are too near (100.0 %): "
            "the scene is closer than 0.50 m reported Z (~0.373 m true distance under water); "
            "move the objects away or the camera back\n");
  EXPECT_TRUE(fs::is_regular_file(out() / "exr" / "000000.exr"));
}

// Oracle: the wall at 0.5 m is valid almost everywhere (the closed form's 0.67 m reported Z).
TEST_F(Cli, NormalRenderHasNoWarning) {
  const fs::path scene = WriteScene(kWallScene);
  const RunResult r = Render(scene, "--frames 1 --ideal");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "render: frame 1/1\n");
  EXPECT_NE(r.out.find("\n  invalid pixels:    "), std::string::npos) << r.out;
}

// Oracle: the bytes a terminal receives (script(1) gives the run one; the terminal turns "\n"
// into "\r\n"). The progress line is rewritten with "\r" and ended after the last frame; a run
// that fails in the middle (the second depth PNG is corrupt) ends it before the error message.
TEST_F(Cli, ProgressLinesEndBeforeTheNextOutput) {
  const fs::path scene = WriteScene(kWallScene);
  const auto on_terminal = [&](const std::string& args) {
    return testing::RunCommand(
        "script -qec \"'" + std::string(AQUATOF_BINARY) + "' " + args + "\" /dev/null </dev/null",
        dir() / "logs");
  };
  const RunResult render = on_terminal("render '" + scene.string() + "' --out '" + out().string() +
                                       "' --frames 2 --ideal");
  ASSERT_EQ(render.exit_code, 0) << render.out;
  EXPECT_NE(render.out.find("\rrender: frame 2/2\r\naquatof render: "), std::string::npos)
      << render.out;

  WriteText(out() / "depth" / "000001.png", "not a PNG\n");
  const RunResult failed =
      on_terminal("reconstruct '" + out().string() + "' --pipeline exact --out '" +
                  (dir() / "rec").string() + "'");
  EXPECT_EQ(failed.exit_code, 2) << failed.out;
  EXPECT_NE(failed.out.find("\rreconstruct: frame 1/2\r\naquatof: error: "), std::string::npos)
      << failed.out;
}

TEST_F(Cli, DemoRunsTheStagesAndPrintsTheTable) {
  const RunResult r = Aquatof("demo --out '" + out().string() + "' --frames 3");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("pipeline  flatness_mm  mean_abs_mm"), std::string::npos) << r.out;
  for (const char* p : {"raw", "calib", "median", "thesis", "exact"})
    EXPECT_NE(r.out.find(std::string("\n  ") + p + " "), std::string::npos) << p << "\n" << r.out;
  // One name per quantity: the in-view figures under summary.csv's names; 3 frames have 2 to
  // track (the first starts the model).
  EXPECT_NE(r.out.find("  completeness_observed  fscore_observed  frames/s  tracked\n"),
            std::string::npos)
      << r.out;
  const std::size_t exact_row = r.out.find("\n  exact ");
  ASSERT_NE(exact_row, std::string::npos) << r.out;
  const std::string exact_line =
      r.out.substr(exact_row + 1, r.out.find('\n', exact_row + 1) - exact_row - 1);
  EXPECT_EQ(exact_line.substr(exact_line.size() - 2), "/2") << exact_line;
  EXPECT_NE(r.out.find("figures:"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::is_regular_file(out() / "figures" / "e2_stages.png"));
  EXPECT_TRUE(fs::is_regular_file(out() / "README.md"));
  std::map<std::string, double> mean_abs;
  const auto rows = testing::ReadCsvRows(out() / "summary.csv");
  ASSERT_EQ(rows.size(), 5u);
  for (const auto& row : rows) mean_abs[row.at("pipeline")] = testing::CsvNumber(row, "mean_abs_m");
  EXPECT_GT(mean_abs["raw"], 0.03);
  EXPECT_LT(mean_abs["exact"], 0.01);
  // Again without --force: bad input, nothing changed.
  const RunResult again = Aquatof("demo --out '" + out().string() + "' --frames 3");
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.err.find("--force"), std::string::npos) << again.err;
}

}  // namespace
}  // namespace aquatof
