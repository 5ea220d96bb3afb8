#include "aquatof/core/fs.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <climits>
#include <cstring>
#include <fstream>
#include <optional>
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

// The first line of a small file, without its line end ("" if it cannot be read).
std::string FirstLineOf(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

// What /proc/PID/stat says of a process: its state (field 3: 'R', 'S', ..., 'Z' for a zombie)
// and its start time in clock ticks after boot (field 22), if the process exists and /proc
// shows it.
struct ProcessStat {
  char state = '?';
  unsigned long long start_ticks = 0;
};
std::optional<ProcessStat> ReadProcessStat(long long pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat;
  if (!std::getline(in, stat)) return std::nullopt;
  // Field 2, the command name, is in parentheses and may hold spaces and parentheses itself:
  // the fields after it are counted from the last ')'. Field 3 is the first after it.
  const std::size_t close = stat.rfind(')');
  if (close == std::string::npos) return std::nullopt;
  std::istringstream fields(stat.substr(close + 1));
  std::string field;
  ProcessStat out;
  if (!(fields >> out.state)) return std::nullopt;
  for (int k = 4; k < 22; ++k) fields >> field;
  if (!(fields >> out.start_ticks)) return std::nullopt;
  return out;
}

std::string HostName() {
  char name[HOST_NAME_MAX + 1] = {};
  if (::gethostname(name, sizeof name - 1) != 0) return "";
  return name;
}

std::string PidNamespace() {
  std::error_code ec;
  const fs::path target = fs::read_symlink("/proc/self/ns/pid", ec);
  return ec ? std::string() : target.string();
}

bool IsStagingName(const std::string& name) {
  return name.size() > 1 && name[0] == '.' && name.find(".staging-", 1) != std::string::npos;
}

}  // namespace

StagingOwner StagingOwner::OfThisProcess() {
  StagingOwner o;
  o.host = HostName();
  o.boot_id = FirstLineOf("/proc/sys/kernel/random/boot_id");
  o.pid_namespace = PidNamespace();
  o.pid = static_cast<long long>(::getpid());
  const std::optional<ProcessStat> stat = ReadProcessStat(o.pid);
  o.start_ticks = stat ? stat->start_ticks : 0;
  return o;
}

std::string StagingOwner::ToText() const {
  std::ostringstream s;
  s << "aquatof-staging-owner/1\n"
    << "host " << host << "\n"
    << "boot_id " << boot_id << "\n"
    << "pid_namespace " << pid_namespace << "\n"
    << "pid " << pid << "\n"
    << "start_ticks " << start_ticks << "\n";
  return s.str();
}

bool StagingOwner::FromText(const std::string& text, StagingOwner* out) {
  std::istringstream lines(text);
  std::string line;
  if (!std::getline(lines, line) || line != "aquatof-staging-owner/1") return false;
  StagingOwner o;
  int seen = 0;
  while (std::getline(lines, line)) {
    const std::size_t space = line.find(' ');
    if (space == std::string::npos) return false;
    const std::string key = line.substr(0, space), value = line.substr(space + 1);
    std::istringstream number(value);
    if (key == "host") {
      o.host = value;
    } else if (key == "boot_id") {
      o.boot_id = value;
    } else if (key == "pid_namespace") {
      o.pid_namespace = value;
    } else if (key == "pid") {
      if (!(number >> o.pid) || !number.eof()) return false;
    } else if (key == "start_ticks") {
      if (!(number >> o.start_ticks) || !number.eof()) return false;
    } else {
      return false;
    }
    ++seen;
  }
  if (seen != 5) return false;
  *out = o;
  return true;
}

bool StagingOwner::ProvablyGone() const {
  if (host.empty() || boot_id.empty() || pid_namespace.empty() || pid <= 0 || start_ticks == 0)
    return false;
  const StagingOwner self = OfThisProcess();
  // Another host (or another boot, or another pid namespace: pids mean something else there).
  if (self.start_ticks == 0 || host != self.host || boot_id != self.boot_id ||
      pid_namespace != self.pid_namespace)
    return false;
  if (pid > INT_MAX) return false;  // not a pid this process could have written
  // kill(pid, 0) sees every process of the namespace, also where /proc hides other users'
  // (hidepid): EPERM means it exists.
  if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) return true;
  // The pid reused by another process, or the owner a zombie (dead, its parent not having
  // reaped it yet: it writes nothing any more).
  const std::optional<ProcessStat> stat = ReadProcessStat(pid);
  return stat && (stat->start_ticks != start_ticks || stat->state == 'Z' || stat->state == 'X');
}

std::vector<fs::path> RemoveAbandonedStagingDirectories(const fs::path& parent) {
  std::vector<fs::path> abandoned, removed;
  std::error_code ec;
  fs::directory_iterator it(parent.empty() ? fs::path(".") : parent, ec);
  for (; !ec && it != fs::directory_iterator(); it.increment(ec)) {
    const fs::path& dir = it->path();
    if (!IsStagingName(dir.filename().string())) continue;
    std::error_code status_ec;
    if (!fs::is_directory(fs::symlink_status(dir, status_ec))) continue;
    std::ifstream in(dir / kStagingOwnerFile, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    StagingOwner owner;
    if (in && StagingOwner::FromText(text.str(), &owner) && owner.ProvablyGone())
      abandoned.push_back(dir);
  }
  for (const fs::path& dir : abandoned) {
    std::error_code remove_ec;
    fs::remove_all(dir, remove_ec);
    if (!remove_ec) removed.push_back(dir);
  }
  return removed;
}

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

AtomicFileWriter::AtomicFileWriter(const fs::path& path, bool force) : path_(path) {
  std::error_code ec;
  if (!force && fs::exists(fs::symlink_status(path, ec))) throw AlreadyExists(path);
  CreateParentDirectories(path);
  temporary_ = TemporarySibling(path);
  // POSIX calls rather than a stream: a full disk or a read-only folder is then reported with
  // the system's own reason (ENOSPC, EROFS, EDQUOT), which a stream's failbit loses.
  fd_ = ::open(temporary_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) Fail("open", errno);
}

AtomicFileWriter::~AtomicFileWriter() {
  if (committed_) return;
  if (fd_ >= 0) ::close(fd_);
  std::error_code ignored;  // a destructor never throws
  fs::remove(temporary_, ignored);
}

void AtomicFileWriter::Fail(const char* what, int error) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  std::error_code ignored;
  fs::remove(temporary_, ignored);
  throw RuntimeError("cannot write " + path_.string() + " (via " + temporary_.string() +
                     "): " + what + ": " + std::strerror(error));
}

void AtomicFileWriter::WriteAll(const char* data, std::size_t size) {
  for (std::size_t done = 0; done < size;) {
    const ssize_t n = ::write(fd_, data + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) Fail("write", n < 0 ? errno : EIO);
    done += static_cast<std::size_t>(n);
  }
}

void AtomicFileWriter::Write(const void* data, std::size_t size) {
  if (fd_ < 0 || committed_)
    throw RuntimeError("AtomicFileWriter::Write after a failure or Commit");
  const char* bytes = static_cast<const char*>(data);
  if (buffer_.size() + size > kBufferBytes) {
    WriteAll(buffer_.data(), buffer_.size());
    buffer_.clear();
  }
  if (size >= kBufferBytes) {
    WriteAll(bytes, size);
  } else {
    buffer_.append(bytes, size);
  }
}

void AtomicFileWriter::Commit() {
  if (fd_ < 0 || committed_)
    throw RuntimeError("AtomicFileWriter::Commit after a failure or Commit");
  WriteAll(buffer_.data(), buffer_.size());
  buffer_.clear();
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) Fail("close", errno);
  std::error_code ec;
  fs::rename(temporary_, path_, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temporary_, ignored);
    throw RuntimeError("cannot rename " + temporary_.string() + " to " + path_.string() + ": " +
                       ec.message());
  }
  committed_ = true;
}

void WriteFileAtomic(const fs::path& path, const std::string& contents, bool force) {
  AtomicFileWriter writer(path, force);
  writer.Write(contents.data(), contents.size());
  writer.Commit();
}

StagedDirectory::StagedDirectory(const fs::path& final_dir, bool force)
    : final_(WithoutTrailingSeparator(final_dir)), force_(force) {
  std::error_code ec;
  if (!force_ && fs::exists(fs::symlink_status(final_, ec))) throw AlreadyExists(final_);
  CreateParentDirectories(final_);
  RemoveAbandonedStagingDirectories(final_.parent_path());
  // create_directory() reports false when the name is taken (e.g. left over by a crashed
  // process that had the same pid), so a few attempts always find a fresh one.
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path candidate = HiddenSibling(final_, "staging");
    if (fs::create_directory(candidate, ec)) {
      staging_ = candidate;
      // Written whole or not at all: a record that exists is complete, so a process killed
      // while writing it leaves a directory without a record, never a half one.
      try {
        WriteFileAtomic(staging_ / kStagingOwnerFile, StagingOwner::OfThisProcess().ToText(),
                        /*force=*/false);
      } catch (...) {
        fs::remove_all(staging_, ec);
        throw;
      }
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
  // The owner record is not part of the output: removed once the directory is in place, so that
  // until then a killed process leaves a staging directory that the next run can prove
  // abandoned. (A kill in the instant after the rename leaves the record, a hidden file, in the
  // complete result; nothing reads it there.)
  std::error_code ignored;
  fs::remove(final_ / kStagingOwnerFile, ignored);
  if (!trash.empty()) fs::remove_all(trash, ignored);  // a leftover trash is harmless
}

}  // namespace aquatof
