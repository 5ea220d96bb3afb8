#pragma once
// Output files and directories are never half-written and never silently overwritten:
// everything is written to a temporary sibling, then renamed into place.
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace aquatof {

// A directory being written. The constructor refuses an existing final directory unless
// `force` (InputError naming it, mentioning --force), creates missing parent directories and a
// hidden staging sibling ".NAME.staging-PID-N"; content goes into staging(); Commit() renames it
// to the final path (replacing an old one only then); if the object is destroyed without
// Commit(), the staging directory is removed. File system failures throw RuntimeError.
//
// A process killed while writing cannot remove its staging directory, so each one holds an
// owner record (kStagingOwnerFile, removed just before the rename) and the constructor first
// removes the staging siblings, of any NAME in the same parent, whose owner is provably gone:
// RemoveAbandonedStagingDirectories.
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

// The process that owns a staging directory. A pid alone does not identify a process on a
// shared file system (another host's pid, a pid reused after the owner died), so the record
// also holds the host name, the kernel's boot id, the pid namespace and the process's start
// time (clock ticks after boot, /proc/PID/stat field 22). Empty strings / 0: unknown.
struct StagingOwner {
  std::string host;
  std::string boot_id;
  std::string pid_namespace;
  long long pid = 0;
  unsigned long long start_ticks = 0;

  static StagingOwner OfThisProcess();
  // The record's text ("aquatof-staging-owner/1", then one "key value" line per field).
  std::string ToText() const;
  // False (and `out` unchanged) if `text` is not a complete record.
  static bool FromText(const std::string& text, StagingOwner* out);
  // True only if the owner ran on this host (same host name, boot and pid namespace, all
  // known) and no longer runs: no process has its pid, or the one that has it started at
  // another time (the pid was reused). A live owner, another host's, or one that cannot be
  // checked is not gone.
  bool ProvablyGone() const;
};

// The owner record's name inside a staging directory.
inline constexpr const char* kStagingOwnerFile = ".aquatof-staging-owner";

// Removes the staging directories ".NAME.staging-*" in `parent` whose owner record says their
// owner is provably gone (StagingOwner::ProvablyGone); those of live owners, of other hosts and
// those without a readable record are left alone. Returns the directories removed; never throws
// (a directory that cannot be removed is left for the next run).
std::vector<std::filesystem::path> RemoveAbandonedStagingDirectories(
    const std::filesystem::path& parent);

// Writes `contents` to a temporary sibling of `path` and renames it into place, creating
// missing parent directories. Refuses an existing file unless `force` (InputError); write
// failures throw RuntimeError with the system's reason. (All writers in core/ use it or
// AtomicFileWriter.)
void WriteFileAtomic(const std::filesystem::path& path, const std::string& contents, bool force);
// A file written in pieces (an output too large to hold in memory twice, e.g. a
// 10-million-triangle PLY) with WriteFileAtomic's guarantees: the pieces go (buffered) to a
// temporary sibling, Commit() renames it into place; destroyed without Commit() (an exception
// while producing the pieces), the temporary is removed. Refuses an existing file unless
// `force` (InputError); failures throw RuntimeError with the system's reason.
class AtomicFileWriter {
 public:
  AtomicFileWriter(const std::filesystem::path& path, bool force);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  void Write(const void* data, std::size_t size);
  void Write(const std::string& bytes) { Write(bytes.data(), bytes.size()); }
  void Commit();

 private:
  static constexpr std::size_t kBufferBytes = std::size_t{1} << 20;
  [[noreturn]] void Fail(const char* what, int error);
  void WriteAll(const char* data, std::size_t size);

  std::filesystem::path path_;
  std::filesystem::path temporary_;
  int fd_ = -1;
  std::string buffer_;
  bool committed_ = false;
};

// A unique temporary sibling name for `path` (same directory, hidden, with pid and a counter),
// keeping the extension last: "dir/a.png" -> "dir/.a.tmp-PID-N.png". Nothing is created. (A
// writer killed between writing and renaming leaves it; it has no room for an owner record, so
// no run removes it, unless it is inside a staging directory, which goes with it.)
std::filesystem::path TemporarySibling(const std::filesystem::path& path);
// Creates the missing parent directories of `path` (nothing if it has no parent); throws
// RuntimeError naming the directory that cannot be created.
void CreateParentDirectories(const std::filesystem::path& path);
// Reads a whole file; throws InputError naming it if it cannot be read.
std::string ReadFile(const std::filesystem::path& path);

}  // namespace aquatof
