#pragma once
// What every harness shares: the input is written to a file in a private temporary directory and
// read by our parser exactly as the CLI reads it (the parsers take paths). InputError is the
// normal outcome for bad input (exit 2); any other exception is a finding and aborts with its
// type and message, so libFuzzer records the input as a crash. Crashes, UB, leaks and hangs are
// caught by the sanitizers and by libFuzzer's -timeout / -rss_limit_mb.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <typeinfo>

#include "aquatof/core/error.h"

namespace aquatof::fuzz {

// A directory of this process's own, removed at exit.
inline const std::filesystem::path& WorkDir() {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/aquatof-fuzz-XXXXXX";
    if (!mkdtemp(pattern.data())) {
      std::perror("mkdtemp");
      std::abort();
    }
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(WorkDir(), ec);
    });
    return std::filesystem::path(pattern);
  }();
  return dir;
}

inline void WriteBytes(const std::filesystem::path& path, const std::uint8_t* data,
                       std::size_t size) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", path.c_str());
    std::abort();
  }
}

inline std::filesystem::path WriteInput(const std::string& name, const std::uint8_t* data,
                                        std::size_t size) {
  const std::filesystem::path path = WorkDir() / name;
  WriteBytes(path, data, size);
  return path;
}

// Runs `parse`; InputError is expected, anything else is a finding.
template <typename F>
void ExpectOnlyInputError(F&& parse) {
  try {
    parse();
  } catch (const InputError&) {
    // Bad input, reported as the CLI would (exit 2).
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: finding: %s: %s\n", typeid(e).name(), e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "fuzz: finding: an exception not derived from std::exception\n");
    std::abort();
  }
}

}  // namespace aquatof::fuzz
