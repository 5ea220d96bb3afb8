#pragma once
// Helpers shared by every test module: a per-test temporary directory, whole-file writes,
// directory listings, and the message of an expected InputError.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "aquatof/core/error.h"

namespace aquatof::testing {

// A fresh, empty directory under the system temporary directory, removed with its content when
// the object goes. Its name, "aquatof_SUITE_TEST_PID", is unique per process and test, so tests
// run in parallel (ctest -j) never share one. Construct it inside a test (or a fixture), where
// gtest knows the current test's name.
class TempDir {
 public:
  TempDir() : path_(std::filesystem::temp_directory_path() / UniqueName()) {
    std::filesystem::remove_all(path_);  // a leftover of a crashed run with the same pid
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  static std::string UniqueName() {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = "aquatof_";
    name += info != nullptr ? info->test_suite_name() : "no_suite";
    name += '_';
    name += info != nullptr ? info->name() : "no_test";
    name += '_';
    name += std::to_string(::getpid());
    // Parameterised tests are named "Prefix/Suite.Test/0": keep the directory one level deep.
    std::replace(name.begin(), name.end(), '/', '_');
    return name;
  }

  std::filesystem::path path_;
};

// Writes `text` (any bytes, NULs included) to `path` exactly, creating missing parent
// directories; a fatal test failure (of the calling helper) if the write fails.
inline void WriteText(const std::filesystem::path& path, const std::string& text) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

// The names in `dir`, sorted, hidden ones included: leftover temporaries show up here.
inline std::vector<std::string> ListEntries(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const std::filesystem::directory_entry& entry : std::filesystem::directory_iterator(dir)) {
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

// The what() of the InputError `f` throws; "no error" if it throws nothing. Any other exception
// type escapes and fails the test.
inline std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// The whole content of a file ("" if it cannot be read).
inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The lines of `text`, without their line ends.
inline std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream s(text);
  for (std::string line; std::getline(s, line);) out.push_back(line);
  return out;
}

// A CSV file without quoted fields (e.g. an experiment's summary.csv) as one map per data row,
// column name -> field; empty if the file is missing or empty.
inline std::vector<std::map<std::string, std::string>> ReadCsvRows(
    const std::filesystem::path& path) {
  auto split = [](const std::string& line) {
    std::vector<std::string> fields;
    std::stringstream s(line);
    for (std::string f; std::getline(s, f, ',');) fields.push_back(f);
    return fields;
  };
  const std::vector<std::string> lines = Lines(ReadText(path));
  std::vector<std::map<std::string, std::string>> rows;
  if (lines.empty()) return rows;
  const std::vector<std::string> header = split(lines[0]);
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> fields = split(lines[i]);
    std::map<std::string, std::string>& row = rows.emplace_back();
    for (std::size_t k = 0; k < header.size() && k < fields.size(); ++k) row[header[k]] = fields[k];
  }
  return rows;
}

// The number in `column` of a ReadCsvRows row (a test failure and 0 if there is no such column).
inline double CsvNumber(const std::map<std::string, std::string>& row, const std::string& column) {
  const auto it = row.find(column);
  if (it == row.end()) {
    ADD_FAILURE() << "no column " << column;
    return 0;
  }
  return std::stod(it->second);
}

// A scene file: the tiled pool wall 0.5 m in front of a static camera under water (the default
// housing, clear water), one frame; the smallest meaningful input of `aquatof render` / `sweep`.
constexpr const char* kWallScene =
    "format: aquatof-scene/1\n"
    "housing:\n"
    "  air_gap_m: 0.002\n"
    "  port: {material: pmma, thickness_m: 0.003}\n"
    "medium: {kind: water, temperature_c: 20}\n"
    "objects:\n"
    "  - asset: builtin:pool_wall\n"
    "    pose: {translation_m: [0, 0, 0.5]}\n"
    "camera: {trajectory: static, frames: 1}\n";

// 'PATH' for the shell (test paths hold no quotes). Built by appending: GCC 12's -Wrestrict
// false positive on "'" + std::string.
inline std::string ShellQuote(const std::filesystem::path& p) {
  std::string q(1, '\'');
  q.append(p.string());
  q.push_back('\'');
  return q;
}

// The result of a shell command: its exit code (-1 if it did not exit normally) and output.
struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// Runs `command` through the shell, stdout and stderr captured in files under `log_dir`.
inline CommandResult RunCommand(const std::string& command, const std::filesystem::path& log_dir) {
  std::filesystem::create_directories(log_dir);
  const std::filesystem::path out_file = log_dir / "stdout.txt", err_file = log_dir / "stderr.txt";
  const std::string full = command + " >'" + out_file.string() + "' 2>'" + err_file.string() + "'";
  const int status = std::system(full.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadText(out_file);
  r.err = ReadText(err_file);
  return r;
}

#ifdef AQUATOF_BINARY
// The aquatof binary (the test modules' AQUATOF_BINARY) run with `args`, already quoted where
// needed; output captured under `log_dir`.
inline CommandResult RunAquatof(const std::string& args, const std::filesystem::path& log_dir) {
  return RunCommand(std::string("'") + AQUATOF_BINARY + "' " + args, log_dir);
}
#endif

}  // namespace aquatof::testing
