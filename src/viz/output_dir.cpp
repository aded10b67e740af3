// Crash-safe, exclusive output files and folders (see include/juggler/viz/output_dir.h).
#include "juggler/viz/output_dir.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <vector>

namespace juggler::viz {

namespace fs = std::filesystem;

namespace {

std::atomic<unsigned long> g_sequence{0};

/// "<pid>-<n>": unique among the live processes and the calls of this one.
std::string unique_suffix() { return std::to_string(::getpid()) + "-" + std::to_string(++g_sequence); }

std::string errno_text(int e) { return std::strerror(e); }

bool has_control(std::string_view s) {
  for (const char c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return true;
  return false;
}

/// Whether `name` is "<base><tag><digits>-<digits>" (a staging or aside folder of `base`).
bool is_sibling(const std::string& name, const std::string& base, const char* tag) {
  const std::string head = base + tag;
  if (name.size() <= head.size() || name.compare(0, head.size(), head) != 0) return false;
  int dashes = 0;
  bool digit = false;
  for (std::size_t i = head.size(); i < name.size(); ++i) {
    if (name[i] == '-' && digit && dashes == 0) {
      ++dashes;
      digit = false;
    } else if (name[i] >= '0' && name[i] <= '9') {
      digit = true;
    } else {
      return false;
    }
  }
  return dashes == 1 && digit;
}

bool looks_like_sibling(const std::string& name) {
  for (const char* tag : {".tmp-", ".old-"}) {
    const std::size_t at = name.rfind(tag);
    if (at != std::string::npos && at > 0 && is_sibling(name, name.substr(0, at), tag)) return true;
  }
  return false;
}

void fsync_path(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

/// rename(2) with RENAME_EXCHANGE; errno set when it fails.
int exchange(const std::string& a, const std::string& b, bool enabled) {
  if (!enabled) {
    errno = ENOSYS;
    return -1;
  }
#ifdef RENAME_EXCHANGE
  return ::renameat2(AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), RENAME_EXCHANGE);
#else
  errno = ENOSYS;
  return -1;
#endif
}

}  // namespace

std::string check_file_name(std::string_view name) {
  if (name.empty()) return "an empty file name";
  if (name == "." || name == "..") return "the file name '" + std::string(name) + "' names a folder";
  if (name.size() > 255) return "a file name of " + std::to_string(name.size()) + " bytes (at most 255)";
  if (has_control(name)) return "a control character in a file name";
  if (name.find('/') != std::string_view::npos)
    return "the file name '" + std::string(name) + "' is a path (absolute, or with a folder): expected one name inside the output folder";
  return "";
}

// ---- File ----------------------------------------------------------------------------
File::File(int fd, std::string path, std::shared_ptr<int> open_count)
    : fd_(fd), path_(std::move(path)), open_count_(std::move(open_count)) {
  buf_.reserve(kChunk + 4096);
  if (open_count_) ++*open_count_;
}

File::File(File&& o) noexcept
    : fd_(o.fd_), path_(std::move(o.path_)), buf_(std::move(o.buf_)), open_count_(std::move(o.open_count_)) {
  o.fd_ = -1;
}

File& File::operator=(File&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) {
      ::close(fd_);
      if (open_count_) --*open_count_;
    }
    fd_ = o.fd_;
    path_ = std::move(o.path_);
    buf_ = std::move(o.buf_);
    open_count_ = std::move(o.open_count_);
    o.fd_ = -1;
  }
  return *this;
}

File::~File() {
  if (fd_ >= 0) {
    ::close(fd_);
    if (open_count_) --*open_count_;
  }
}

void File::flush() {
  if (fd_ < 0) throw OutputError("write to " + path_ + ": the file is closed");
  std::size_t done = 0;
  while (done < buf_.size()) {
    const ssize_t n = ::write(fd_, buf_.data() + done, buf_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw OutputError("cannot write " + path_ + ": " + errno_text(errno));
    done += static_cast<std::size_t>(n);
  }
  buf_.clear();
}

void File::close() {
  if (fd_ < 0) return;
  flush();
  const int fd = fd_;
  fd_ = -1;
  if (open_count_) --*open_count_;
  const bool synced = ::fsync(fd) == 0 || errno == EINVAL;  // EINVAL: a file system without fsync
  const int e = errno;
  if (::close(fd) != 0 || !synced) throw OutputError("cannot write " + path_ + ": " + errno_text(synced ? errno : e));
}

File create_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
  if (fd < 0) {
    const int e = errno;
    struct stat st {};
    if (e == EEXIST && ::lstat(path.c_str(), &st) == 0 && S_ISLNK(st.st_mode))
      throw OutputError("cannot create " + path + ": a symbolic link is there (not followed)");
    throw OutputError("cannot create " + path + ": " + errno_text(e));
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || st.st_nlink != 1) {
    ::close(fd);
    throw OutputError("cannot create " + path + ": what was opened is not a new regular file");
  }
  return File(fd, path, nullptr);
}

// ---- AtomicFile ----------------------------------------------------------------------
AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  const fs::path p(path_);
  if (const std::string e = check_file_name(p.filename().string()); !e.empty())
    throw OutputError("cannot write " + path_ + ": " + e);
  temp_ = path_ + ".tmp-" + unique_suffix();
  file_ = create_file(temp_);
}

AtomicFile::~AtomicFile() {
  if (done_ || temp_.empty()) return;
  file_ = File();  // close quietly
  ::unlink(temp_.c_str());
}

void AtomicFile::commit() {
  if (done_) return;
  file_.close();
  if (::rename(temp_.c_str(), path_.c_str()) != 0) {
    const int e = errno;
    ::unlink(temp_.c_str());
    done_ = true;
    throw OutputError("cannot write " + path_ + ": rename from " + temp_ + ": " + errno_text(e));
  }
  done_ = true;
}

bool write_file_atomic(const std::string& path, std::string_view content, std::string* error) {
  try {
    AtomicFile f(path);
    f.file().write(content);
    f.commit();
    return true;
  } catch (const std::exception& e) {
    if (error) *error = e.what();
    return false;
  }
}

// ---- OutputDir -----------------------------------------------------------------------
std::string check_output_dir(const std::string& target, const OutputOptions& options) {
  if (target.empty()) return "an empty output folder name";
  if (has_control(target)) return "the output folder name has a control character";
  const fs::path p = fs::path(target).lexically_normal();
  fs::path last = p.filename();
  if (last.empty()) last = p.parent_path().filename();  // "out/" -> "out"
  const std::string base = last.string();
  if (base.empty() || base == "." || base == ".." || p == fs::path("/"))
    return "output folder '" + target + "': expected a folder name to create or replace, not '" + p.string() + "'";
  if (looks_like_sibling(base))
    return "output folder '" + target + "': the name has the form of another run's temporary folder (<name>.tmp-P-N / .old-P-N)";
  if (!options.allow_outside) {
    std::error_code ec;
    const fs::path cwd = fs::canonical(fs::current_path(ec), ec);
    const fs::path resolved = ec ? fs::path() : fs::weakly_canonical(fs::absolute(p, ec), ec);
    if (ec) return "output folder '" + target + "': cannot resolve it: " + ec.message();
    auto r = resolved.begin();
    bool inside = true;
    for (auto c = cwd.begin(); c != cwd.end(); ++c, ++r)
      if (r == resolved.end() || *r != *c) {
        inside = false;
        break;
      }
    if (!inside || r == resolved.end())
      return "output folder '" + target + "' resolves to " + resolved.string() + ", outside the working folder " +
             cwd.string() + " (pass --allow-outside-output, OutputOptions::allow_outside, to write there)";
  }
  return "";
}

OutputDir::OutputDir(const std::string& target, const OutputOptions& options) {
  if (const std::string e = check_output_dir(target, options); !e.empty()) throw OutputError(e);
  exchange_ = options.exchange;
  fs::path p = fs::path(target).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  target_ = p.string();
  const std::string base = p.filename().string();
  const fs::path parent = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw OutputError("cannot create the folder " + parent.string() + " of the output folder " + target_ + ": " + ec.message());

  // 2. the lock
  lock_path_ = target_ + ".lock";
  lock_fd_ = ::open(lock_path_.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0666);
  if (lock_fd_ < 0)
    throw OutputError("cannot open the lock file " + lock_path_ + " of the output folder " + target_ + ": " + errno_text(errno));
  struct stat st {};
  if (::fstat(lock_fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw OutputError("the lock file " + lock_path_ + " of the output folder " + target_ + " is not a regular file");
  }
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    ::close(lock_fd_);
    lock_fd_ = -1;
    if (e == EWOULDBLOCK)
      throw OutputError("output folder '" + target_ + "' is in use by another run (" + lock_path_ +
                        " is locked): wait for it to end, or choose another output folder");
    throw OutputError("cannot lock " + lock_path_ + ": " + errno_text(e));
  }

  // The target, if there, must be a real folder (not a file, not a symlink to follow).
  struct stat tst {};
  const bool exists = ::lstat(target_.c_str(), &tst) == 0;
  if (exists && !S_ISDIR(tst.st_mode)) {
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw OutputError("output folder '" + target_ + "' exists and is " +
                      (S_ISLNK(tst.st_mode) ? "a symbolic link" : "not a folder") + ": not replaced");
  }

  // 3. what a killed run left (we hold the lock: no live run owns these)
  std::vector<fs::path> tmp, old;
  for (const fs::directory_entry& e : fs::directory_iterator(parent, ec)) {
    const std::string n = e.path().filename().string();
    if (is_sibling(n, base, ".tmp-")) tmp.push_back(e.path());
    else if (is_sibling(n, base, ".old-")) old.push_back(e.path());
  }
  if (!exists && !old.empty()) {
    if (::rename(old.back().c_str(), target_.c_str()) == 0) old.pop_back();
  }
  for (const auto* list : {&tmp, &old})
    for (const fs::path& q : *list) fs::remove_all(q, ec);

  // 4. the fresh folder
  staging_ = target_ + ".tmp-" + unique_suffix();
  if (::mkdir(staging_.c_str(), 0777) != 0) {
    const int e = errno;
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw OutputError("cannot create " + staging_ + ": " + errno_text(e));
  }
}

OutputDir::~OutputDir() {
  if (!committed_ && !staging_.empty()) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

std::string OutputDir::path(std::string_view name) const {
  if (const std::string e = check_file_name(name); !e.empty()) throw OutputError("output folder " + target_ + ": " + e);
  return staging() + "/" + std::string(name);
}

File OutputDir::create(std::string_view name) {
  if (committed_) throw OutputError("output folder " + target_ + ": already committed");
  File f = create_file(path(name));
  f.open_count_ = open_count_;
  ++*open_count_;
  return f;
}

void OutputDir::write_file(std::string_view name, std::string_view content) {
  File f = create(name);
  f.write(content);
  f.close();
}

void OutputDir::commit() {
  if (committed_) return;
  if (*open_count_ > 0)
    throw OutputError("output folder " + target_ + ": commit with " + std::to_string(*open_count_) + " file(s) still open");
  fsync_path(staging_);
  const std::string parent = fs::path(target_).parent_path().empty() ? "." : fs::path(target_).parent_path().string();
  struct stat st {};
  if (::lstat(target_.c_str(), &st) != 0) {
    if (::rename(staging_.c_str(), target_.c_str()) != 0)
      throw OutputError("cannot put " + staging_ + " in place of " + target_ + ": " + errno_text(errno));
  } else if (exchange(staging_, target_, exchange_) == 0) {
    std::error_code ec;
    fs::remove_all(staging_, ec);  // the old outputs, now under the temporary name
  } else if (errno == EINVAL || errno == ENOSYS || errno == ENOTSUP || errno == EOPNOTSUPP) {
    const std::string aside = target_ + ".old-" + unique_suffix();
    if (::rename(target_.c_str(), aside.c_str()) != 0)
      throw OutputError("cannot move " + target_ + " aside: " + errno_text(errno));
    if (::rename(staging_.c_str(), target_.c_str()) != 0) {
      const int e = errno;
      ::rename(aside.c_str(), target_.c_str());
      throw OutputError("cannot put " + staging_ + " in place of " + target_ + ": " + errno_text(e));
    }
    std::error_code ec;
    fs::remove_all(aside, ec);
  } else {
    throw OutputError("cannot swap " + staging_ + " and " + target_ + ": " + errno_text(errno));
  }
  fsync_path(parent);
  committed_ = true;
}

}  // namespace juggler::viz
