// Writing a file so that it appears whole or not at all: the bytes go to a temporary file beside
// the target (same directory, so rename() is atomic), are flushed, then renamed over it. A
// failure removes the temporary file and leaves any existing file untouched.
#ifndef IMOS_IO_ATOMIC_FILE_H_
#define IMOS_IO_ATOMIC_FILE_H_

#include <cstddef>
#include <string>

namespace imos::io {

/// Writes `size` bytes at `data` to `path` atomically, keeping the permissions of a file it
/// replaces. Throws IoError "<path>: <what> (<errno text>)".
void write_file_atomically(const std::string& path, const void* data, size_t size);

}  // namespace imos::io

#endif  // IMOS_IO_ATOMIC_FILE_H_
