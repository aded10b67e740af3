#pragma once
// Files a run writes (docs/bad_input.md, "Outputs"): no symlink followed, no name that
// leaves its folder, no truncated file under a final name, one run per output folder.
//
//   viz::OutputDir out("juggler_output/case1");  // lock, then a fresh sibling folder
//   viz::File f = out.create("case1_ball.csv");   // O_CREAT|O_EXCL|O_NOFOLLOW, fstat-checked
//   f.write("t,x\n");
//   f.close();
//   out.commit();                                 // the new folder replaces the old one whole
//
// OutputDir's sequence (a kill at any point leaves the previous complete outputs):
//  1. refuse a target that is not a plain folder path, or (unless OutputOptions::allow_outside)
//     one that resolves outside the working folder;
//  2. create the parent, flock(LOCK_EX | LOCK_NB) "<target>.lock" beside the target (a
//     killed run's lock goes with its process): a second run into a busy folder is refused;
//  3. recover what a killed run left: "<target>.old-P-N" put back when the target is
//     missing (kill between the two renames of step 5's fallback), every other
//     "<target>.tmp-P-N" / ".old-P-N" removed;
//  4. write everything into the fresh folder "<target>.tmp-<pid>-<n>";
//  5. commit(): fsync the files and the folder, then renameat2(RENAME_EXCHANGE) swaps the
//     new folder and the old target in one step (plain rename when there is no old
//     target); the old outputs, now under the .tmp name, are removed. Where the file
//     system cannot exchange: rename target -> "<target>.old-P-N", rename the new folder
//     -> target, remove the old one.
// Without commit() (an exception, a failed run) the new folder is removed and the target
// is untouched.
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

namespace juggler::viz {

/// Every refusal of the output layer (a busy folder, a name that leaves the folder, a
/// symlink where a file goes, a failed write), with the path in the message.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// "" when `name` is a file name a writer may create inside its folder: one path
/// component, not empty, not "." or "..", no '/', no control character, at most 255
/// bytes; else what is wrong.
std::string check_file_name(std::string_view name);

/// A file open for writing, buffered (64 KiB); close() flushes, fsyncs and reports.
/// Destroying an open File closes it quietly (its data may be incomplete: only a
/// committed AtomicFile or OutputDir gives it a final name).
class File {
 public:
  File() = default;
  File(File&& o) noexcept;
  File& operator=(File&& o) noexcept;
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  ~File();
  bool is_open() const { return fd_ >= 0; }
  const std::string& path() const { return path_; }
  /// The pending bytes: append to it, then call flush_if_full().
  std::string& buffer() { return buf_; }
  void write(std::string_view s) {
    buf_.append(s);
    flush_if_full();
  }
  void flush_if_full() {
    if (buf_.size() >= kChunk) flush();
  }
  void flush();  ///< throws OutputError naming the file
  void close();  ///< flush, fsync, close; throws OutputError

 private:
  friend File create_file(const std::string& path);
  File(int fd, std::string path, std::shared_ptr<int> open_count);
  friend class OutputDir;
  static constexpr std::size_t kChunk = 1 << 16;
  int fd_ = -1;
  std::string path_, buf_;
  std::shared_ptr<int> open_count_;  ///< the OutputDir's count of open files
};

/// Creates `path` (O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC: an existing file,
/// a symlink, even a dangling one, is refused) and checks with fstat that what it opened
/// is a regular file with one link. Throws OutputError.
File create_file(const std::string& path);

/// A single file written alone: to "<path>.tmp-<pid>-<n>" beside it, renamed onto `path`
/// at commit() (rename replaces a symlink there, never writes through it). Destroyed
/// without commit(), the temporary file is removed and `path` keeps what it had.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path);  ///< checks the file name, creates the temporary
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();
  File& file() { return file_; }
  const std::string& path() const { return path_; }
  void commit();  ///< close, rename into place; throws OutputError

 private:
  std::string path_, temp_;
  File file_;
  bool done_ = false;
};

/// `content` to `path` through an AtomicFile; false and the reason in `error`.
bool write_file_atomic(const std::string& path, std::string_view content, std::string* error = nullptr);

struct OutputOptions {
  /// Let the target resolve outside the working folder (the programs'
  /// --allow-outside-output). Off: "output: ../../elsewhere" is refused.
  bool allow_outside = false;
  /// Swap with renameat2(RENAME_EXCHANGE) where the file system can; false: always the
  /// two-rename fallback of step 5 (tests).
  bool exchange = true;
};

/// "" when `target` may be an output folder (see OutputDir, step 1), else why not.
std::string check_output_dir(const std::string& target, const OutputOptions& options = {});

class OutputDir {
 public:
  /// Steps 1 to 4 above; throws OutputError (a busy folder: "output folder '<target>' is
  /// in use by another run (<target>.lock is locked)").
  explicit OutputDir(const std::string& target, const OutputOptions& options = {});
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  const std::string& target() const { return target_; }
  /// The folder being written ("<target>.tmp-<pid>-<n>"); after commit(), the target.
  const std::string& staging() const { return committed_ ? target_ : staging_; }
  /// staging()/name, the name checked (check_file_name); throws OutputError.
  std::string path(std::string_view name) const;
  /// A new file in the folder (create_file); it must be closed before commit().
  File create(std::string_view name);
  /// A whole file at once.
  void write_file(std::string_view name, std::string_view content);
  /// Step 5. Throws OutputError when a File of this folder is still open or a rename fails
  /// (the previous outputs are then still in place).
  void commit();
  bool committed() const { return committed_; }

 private:
  std::string target_, staging_, lock_path_;
  bool exchange_ = true;
  int lock_fd_ = -1;
  bool committed_ = false;
  std::shared_ptr<int> open_count_ = std::make_shared<int>(0);
};

}  // namespace juggler::viz
