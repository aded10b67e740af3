#pragma once
// The one way the loaders read an input file (URDF, scenario, sweep): bounded in time
// and in size before a byte is read (docs/bad_input.md, "File kinds and sizes").
//
//   const std::string text = read_input_file(path, 1 << 20, "scenario");
//
// The file is opened with O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY (opening a FIFO
// without a writer does not block, a terminal does not become the controlling one),
// then fstat on the descriptor (no race between the check and the read): anything but
// a regular file (a directory, a FIFO, a character or block device, a socket) is
// refused, and so is a file larger than max_bytes, before any read. The read itself
// stops at max_bytes + 1 (a file that grows meanwhile is refused too).
#include <cstddef>
#include <string>

namespace juggler {

/// The whole content of the regular file at `path`, at most `max_bytes` long. Throws
/// std::runtime_error "<what> '<path>': <problem>", e.g.
///   "scenario file '/dev/zero': is a character device, not a regular file"
///   "URDF: file 'big.urdf': 5000000 bytes, more than the limit of 4194304 bytes"
///   "URDF: file 'x.urdf': cannot open (No such file or directory)".
/// The message names the path the caller gave, never the file's content.
std::string read_input_file(const std::string& path, std::size_t max_bytes, const std::string& what);

/// At most `max_chars` characters of `text`, printable ASCII kept, everything else
/// escaped (\n, \t, \xNN), with "..." when cut: how an error message quotes input text
/// (docs/bad_input.md, "Messages"): a quote is at most max_chars escaped characters.
std::string quote_input(const std::string& text, std::size_t max_chars = 64);

}  // namespace juggler
