// The inputs the fuzz harnesses (fuzz/) found, in tests/core/data/fuzz/<harness>/, each fed to
// its parser as the harness feeds it. Oracle: the parsers' contract (core/include/aquatof/core/
// error.h): bad input is an InputError naming the file (exit 2); any other exception, a crash or
// a sanitizer report fails the test.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "aquatof/core/calibration_file.h"
#include "aquatof/core/error.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> Findings(const std::string& harness) {
  std::vector<fs::path> files;
  const fs::path dir = fs::path(AQUATOF_SOURCE_DIR) / "tests/core/data/fuzz" / harness;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) files.push_back(e.path());
  return files;
}

void ExpectInputErrorNaming(const fs::path& file, const std::function<void()>& parse) {
  const std::string e = testing::ErrorOf(parse);
  EXPECT_NE(e.find(file.filename().string()), std::string::npos) << file << ": " << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
}

// As `aquatof reconstruct --calib` reads calib.json (fuzz/calib_json_fuzz.cpp).
TEST(FuzzFindings, CalibJson) {
  const std::vector<fs::path> files = Findings("calib_json");
  ASSERT_FALSE(files.empty());
  for (const fs::path& f : files) ExpectInputErrorNaming(f, [&] { ReadCalibration(f, 512, 424); });
}

}  // namespace
}  // namespace aquatof
