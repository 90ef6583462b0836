#include "io/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstring>

#include "io/io_error.h"

namespace imos::io {

void write_file_atomically(const std::string& path, const void* data, size_t size) {
  const auto* bytes = static_cast<const uint8_t*>(data);
  static std::atomic<unsigned> counter{0};
  std::string tmp;
  int fd = -1;
  for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
    tmp = path + ".tmp" + std::to_string(::getpid()) + "." + std::to_string(counter++);
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && errno != EEXIST) break;
  }
  if (fd < 0) {
    throw IoError(path + ": cannot create temporary file '" + tmp + "' (" + std::strerror(errno) +
                  ")");
  }
  auto fail = [&](const std::string& what, int e) {
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    throw IoError(path + ": " + what + " (" + std::strerror(e) + ")");
  };
  // Keep the permissions of a file we replace.
  struct stat old;
  if (::stat(path.c_str(), &old) == 0 && S_ISREG(old.st_mode)) ::fchmod(fd, old.st_mode & 07777);
  size_t done = 0;
  while (done < size) {
    const ssize_t r = ::write(fd, bytes + done, size - done);
    if (r < 0) {
      if (errno == EINTR) continue;
      fail("cannot write temporary file '" + tmp + "'", errno);
    }
    done += static_cast<size_t>(r);
  }
  if (::fsync(fd) != 0) fail("cannot write temporary file '" + tmp + "'", errno);
  const int rc = ::close(fd);
  fd = -1;
  if (rc != 0) fail("cannot write temporary file '" + tmp + "'", errno);
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail("cannot replace file", errno);
}

}  // namespace imos::io
