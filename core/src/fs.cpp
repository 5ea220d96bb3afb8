#include "aquatof/core/fs.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include "aquatof/core/error.h"

namespace fs = std::filesystem;

namespace aquatof {
namespace {

// One counter for every temporary name this process makes (files, staging and trash
// directories), so two threads never pick the same name.
std::atomic<unsigned long long> g_temporary_counter{0};

std::string UniqueSuffix() {
  return std::to_string(static_cast<long long>(::getpid())) + "-" +
         std::to_string(g_temporary_counter.fetch_add(1));
}

// "out/" names the directory "out"; without this its filename() would be empty.
fs::path WithoutTrailingSeparator(const fs::path& path) {
  if (path.has_filename() || !path.has_parent_path()) return path;
  return path.parent_path();
}

// A hidden sibling ".NAME.TAG-PID-N" of `path`. (Built with += rather than "." + string: GCC 12
// reports a false -Wrestrict for operator+(const char*, std::string&&).)
fs::path HiddenSibling(const fs::path& path, const std::string& tag) {
  const fs::path clean = WithoutTrailingSeparator(path);
  std::string name = ".";
  name += clean.filename().string();
  name += '.';
  name += tag;
  name += '-';
  name += UniqueSuffix();
  return clean.parent_path() / name;
}

InputError AlreadyExists(const fs::path& path) {
  return InputError(path.string(), 0, "", "already exists; use --force to overwrite");
}

}  // namespace

void CreateParentDirectories(const fs::path& path) {
  const fs::path parent = path.parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) {
    throw RuntimeError("cannot create directory " + parent.string() + ": " + ec.message());
  }
}

fs::path TemporarySibling(const fs::path& path) {
  // The extension is kept last (".depth.tmp-PID-N.png") because some writers (OpenCV) choose
  // the encoder from it.
  const fs::path clean = WithoutTrailingSeparator(path);
  const fs::path file_name = clean.filename();
  std::string name = ".";
  name += file_name.stem().string();
  name += ".tmp-";
  name += UniqueSuffix();
  name += file_name.extension().string();
  return clean.parent_path() / name;
}

std::string ReadFile(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    throw InputError(path.string(), 0, "", "is a directory, expected a file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InputError(path.string(), 0, "", std::string("cannot open: ") + std::strerror(errno));
  }
  std::ostringstream contents;
  contents << in.rdbuf();
  if (in.bad() || contents.bad()) {
    throw InputError(path.string(), 0, "", "read error");
  }
  return std::move(contents).str();
}

void WriteFileAtomic(const fs::path& path, const std::string& contents, bool force) {
  std::error_code ec;
  if (!force && fs::exists(fs::symlink_status(path, ec))) throw AlreadyExists(path);
  CreateParentDirectories(path);
  const fs::path temporary = TemporarySibling(path);
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) {
      throw RuntimeError("cannot write " + path.string() + " (via " + temporary.string() +
                         "): " + std::strerror(errno));
    }
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.close();
    if (!out) {
      fs::remove(temporary, ec);
      throw RuntimeError("cannot write " + path.string() + " (via " + temporary.string() +
                         "): write failed");
    }
  }
  fs::rename(temporary, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw RuntimeError("cannot rename " + temporary.string() + " to " + path.string() + ": " +
                       ec.message());
  }
}

StagedDirectory::StagedDirectory(const fs::path& final_dir, bool force)
    : final_(WithoutTrailingSeparator(final_dir)), force_(force) {
  std::error_code ec;
  if (!force_ && fs::exists(fs::symlink_status(final_, ec))) throw AlreadyExists(final_);
  CreateParentDirectories(final_);
  // create_directory() reports false when the name is taken (e.g. left over by a crashed
  // process that had the same pid), so a few attempts always find a fresh one.
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path candidate = HiddenSibling(final_, "staging");
    if (fs::create_directory(candidate, ec)) {
      staging_ = candidate;
      return;
    }
    if (ec) {
      throw RuntimeError("cannot create directory " + candidate.string() + ": " + ec.message());
    }
  }
  throw RuntimeError("cannot find an unused staging directory name next to " + final_.string());
}

StagedDirectory::~StagedDirectory() {
  if (committed_ || staging_.empty()) return;
  std::error_code ignored;  // a destructor never throws; a leftover hidden directory is harmless
  fs::remove_all(staging_, ignored);
}

void StagedDirectory::Commit() {
  if (committed_) throw RuntimeError("StagedDirectory::Commit called twice for " + final_.string());
  std::error_code ec;
  fs::path trash;
  if (fs::exists(fs::symlink_status(final_, ec))) {
    // Someone may have created it since the constructor checked.
    if (!force_) throw AlreadyExists(final_);
    trash = HiddenSibling(final_, "trash");
    fs::rename(final_, trash, ec);
    if (ec) {
      throw RuntimeError("cannot move " + final_.string() + " out of the way: " + ec.message());
    }
  }
  fs::rename(staging_, final_, ec);
  if (ec) {
    std::error_code ignored;
    if (!trash.empty()) fs::rename(trash, final_, ignored);  // put the old one back
    throw RuntimeError("cannot rename " + staging_.string() + " to " + final_.string() + ": " +
                       ec.message());
  }
  committed_ = true;
  if (!trash.empty()) {
    std::error_code ignored;  // the new directory is in place; a leftover trash is harmless
    fs::remove_all(trash, ignored);
  }
}

}  // namespace aquatof
