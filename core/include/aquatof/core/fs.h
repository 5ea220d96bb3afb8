#pragma once
// Output files and directories are never half-written and never silently overwritten:
// everything is written to a temporary sibling, then renamed into place.
#include <filesystem>
#include <string>

namespace aquatof {

// A directory being written. The constructor refuses an existing final directory unless
// `force` (InputError naming it, mentioning --force), creates missing parent directories and a
// hidden staging sibling ".NAME.staging-PID-N"; content goes into staging(); Commit() renames it
// to the final path (replacing an old one only then); if the object is destroyed without
// Commit(), the staging directory is removed. File system failures throw RuntimeError.
class StagedDirectory {
 public:
  StagedDirectory(const std::filesystem::path& final_dir, bool force);
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  const std::filesystem::path& staging() const { return staging_; }
  const std::filesystem::path& final_path() const { return final_; }
  void Commit();

 private:
  std::filesystem::path final_;
  std::filesystem::path staging_;
  bool force_ = false;
  bool committed_ = false;
};

// Writes `contents` to a temporary sibling of `path` and renames it into place, creating
// missing parent directories. Refuses an existing file unless `force` (InputError); write
// failures throw RuntimeError. (All writers in core/ use it or the same pattern.)
void WriteFileAtomic(const std::filesystem::path& path, const std::string& contents, bool force);
// A unique temporary sibling name for `path` (same directory, hidden, with pid and a counter),
// keeping the extension last: "dir/a.png" -> "dir/.a.tmp-PID-N.png". Nothing is created.
std::filesystem::path TemporarySibling(const std::filesystem::path& path);
// Creates the missing parent directories of `path` (nothing if it has no parent); throws
// RuntimeError naming the directory that cannot be created.
void CreateParentDirectories(const std::filesystem::path& path);
// Reads a whole file; throws InputError naming it if it cannot be read.
std::string ReadFile(const std::filesystem::path& path);

}  // namespace aquatof
