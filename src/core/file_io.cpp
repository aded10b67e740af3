// Bounded reading of input files (include/juggler/core/file_io.h, docs/bad_input.md).
#include "juggler/core/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace juggler {

namespace {

const char* kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder (directory)";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "a special file";
}

struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::string read_input_file(const std::string& path, std::size_t max_bytes, const std::string& what) {
  const std::string who = what + " '" + path + "'";
  auto fail = [&](const std::string& problem) -> void { throw std::runtime_error(who + ": " + problem); };
  if (path.empty()) throw std::runtime_error(what + ": empty file name");
  if (path.find('\0') != std::string::npos) fail("a NUL byte in the file name");
  Fd f;
  do {
    f.fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  } while (f.fd < 0 && errno == EINTR);
  if (f.fd < 0) fail(std::string("cannot open (") + std::strerror(errno) + ")");
  struct stat st {};
  if (::fstat(f.fd, &st) != 0) fail(std::string("cannot stat (") + std::strerror(errno) + ")");
  if (!S_ISREG(st.st_mode)) fail("is " + std::string(kind_of(st.st_mode)) + ", not a regular file");
  const auto size = static_cast<unsigned long long>(st.st_size);
  if (st.st_size < 0 || size > max_bytes)
    fail(std::to_string(size) + " bytes, more than the limit of " + std::to_string(max_bytes) + " bytes");
  std::string text;
  text.resize(static_cast<std::size_t>(size) + 1);  // one more: a file that grew is noticed
  std::size_t got = 0;
  while (got < text.size()) {
    const ssize_t r = ::read(f.fd, &text[got], text.size() - got);
    if (r < 0) {
      if (errno == EINTR) continue;
      fail(std::string("cannot read (") + std::strerror(errno) + ")");
    }
    if (r == 0) break;
    got += static_cast<std::size_t>(r);
    if (got > max_bytes) fail("grew past the limit of " + std::to_string(max_bytes) + " bytes while being read");
    if (got == text.size() && got <= max_bytes) text.resize(std::min(max_bytes + 1, text.size() + 65536));
  }
  text.resize(got);
  return text;
}

std::string quote_input(const std::string& text, std::size_t max_chars) {
  std::string out;
  std::size_t i = 0;
  for (; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    char buf[8];
    if (c == '\n') std::snprintf(buf, sizeof buf, "\\n");
    else if (c == '\t') std::snprintf(buf, sizeof buf, "\\t");
    else if (c == '\r') std::snprintf(buf, sizeof buf, "\\r");
    else if (c == '\\') std::snprintf(buf, sizeof buf, "\\\\");
    else if (c >= 0x20 && c < 0x7F) std::snprintf(buf, sizeof buf, "%c", c);
    else std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned>(c));
    if (out.size() + std::strlen(buf) > max_chars) break;
    out += buf;
  }
  if (i < text.size()) out += "...";
  return out;
}

}  // namespace juggler
