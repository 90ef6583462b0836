#include "io/binary_mesh.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

#include "io/atomic_file.h"

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the binary mesh file stores little-endian arrays and assumes a little-endian host"
#endif

namespace imos::io {
namespace {

constexpr char kMagic[8] = {'I', 'M', 'O', 'S', 'M', 'E', 'S', 'H'};

struct Header {
  char magic[8];
  uint32_t version;
  uint32_t num_vertices;
  uint32_t num_faces;
  uint32_t reserved;
  uint64_t checksum;
};
static_assert(sizeof(Header) == 32, "the header is 32 bytes, without padding");

// Bytes of the arrays after the header: #V by 3 float32, then #F by 3 int32.
uint64_t payload_bytes(uint64_t nv, uint64_t nf) { return 12 * nv + 12 * nf; }

// FNV-1a taken over 64-bit words instead of bytes (8 times fewer multiplications: ~0.3 ms for a
// 116k-face mesh), then over the bytes left. Each step is a bijection of the state, so one
// corrupted word always changes the result.
class Checksum {
 public:
  void add(const void* data, size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (; size >= 8; p += 8, size -= 8) {
      uint64_t w;
      std::memcpy(&w, p, 8);
      h_ = (h_ ^ w) * kPrime;
    }
    for (; size > 0; ++p, --size) h_ = (h_ ^ *p) * kPrime;
  }
  uint64_t value() const { return h_; }

 private:
  static constexpr uint64_t kPrime = 1099511628211ull;
  uint64_t h_ = 1469598103934665603ull;
};

// Checksum of the arrays, V then F, as they lie in the file.
uint64_t checksum_of(const TriMesh& mesh) {
  Checksum c;
  c.add(mesh.V.data(), sizeof(float) * mesh.V.size());
  c.add(mesh.F.data(), sizeof(int32_t) * mesh.F.size());
  return c.value();
}

// Closes a file descriptor when it goes out of scope.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }

 private:
  int fd_;
};

// Reads exactly `size` bytes, or returns false at the end of the file or on an error.
bool read_exactly(int fd, void* data, size_t size) {
  auto* p = static_cast<char*>(data);
  while (size > 0) {
    const ssize_t r = ::read(fd, p, size);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    size -= static_cast<size_t>(r);
  }
  return true;
}

}  // namespace

void write_binary_mesh(const std::string& path, const TriMesh& mesh) {
  const Eigen::Index nv = mesh.V.rows(), nf = mesh.F.rows();
  constexpr Eigen::Index kMaxCount = std::numeric_limits<uint32_t>::max();
  if (nv > kMaxCount || nf > kMaxCount) {
    throw std::invalid_argument("write_binary_mesh: " + std::to_string(nv) + " vertices and " +
                                std::to_string(nf) +
                                " faces do not fit the format's 32-bit counts");
  }
  for (Eigen::Index i = 0; i < mesh.F.size(); ++i) {
    const int32_t v = mesh.F.data()[i];
    if (v < 0 || v >= nv) {
      throw std::invalid_argument("write_binary_mesh: face " + std::to_string(i / 3) +
                                  " has vertex index " + std::to_string(v) + " outside [0, " +
                                  std::to_string(nv) + ")");
    }
  }
  if (!mesh.V.allFinite()) {
    throw std::invalid_argument("write_binary_mesh: non-finite vertex positions");
  }
  Header h{};
  std::memcpy(h.magic, kMagic, sizeof(kMagic));
  h.version = kBinaryMeshVersion;
  h.num_vertices = static_cast<uint32_t>(nv);
  h.num_faces = static_cast<uint32_t>(nf);
  h.checksum = checksum_of(mesh);
  std::vector<char> bytes(sizeof(Header) + payload_bytes(nv, nf));
  char* p = bytes.data();
  std::memcpy(p, &h, sizeof(Header));
  p += sizeof(Header);
  std::memcpy(p, mesh.V.data(), sizeof(float) * mesh.V.size());
  p += sizeof(float) * mesh.V.size();
  std::memcpy(p, mesh.F.data(), sizeof(int32_t) * mesh.F.size());
  write_file_atomically(path, bytes.data(), bytes.size());
}

TriMesh read_binary_mesh(const std::string& path) {
  const Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) throw IoError(path + ": cannot open file (" + std::strerror(errno) + ")");
  auto fail = [&path](const std::string& what) { return IoError(path + ": " + what); };
  struct stat st;
  if (::fstat(fd.get(), &st) != 0) {
    throw fail(std::string("cannot stat the file (") + std::strerror(errno) + ")");
  }
  if (!S_ISREG(st.st_mode)) throw fail("not a regular file");
  Header h;
  if (!read_exactly(fd.get(), &h, sizeof(Header)) ||
      std::memcmp(h.magic, kMagic, sizeof(kMagic)) != 0) {
    throw fail("not an imos binary mesh (no IMOSMESH header)");
  }
  if (h.version != kBinaryMeshVersion) {
    throw fail("binary mesh version " + std::to_string(h.version) + ", expected " +
               std::to_string(kBinaryMeshVersion));
  }
  if (h.num_faces == 0) throw fail("mesh has no triangles");
  // The size must match the counts before anything is allocated from them.
  const uint64_t expected = sizeof(Header) + payload_bytes(h.num_vertices, h.num_faces);
  if (static_cast<uint64_t>(st.st_size) != expected) {
    throw fail("binary mesh of " + std::to_string(h.num_vertices) + " vertices and " +
               std::to_string(h.num_faces) + " faces should have " + std::to_string(expected) +
               " bytes, the file has " + std::to_string(st.st_size) + " (truncated or corrupt)");
  }
  TriMesh mesh;
  mesh.V.resize(h.num_vertices, 3);
  mesh.F.resize(h.num_faces, 3);
  if (!read_exactly(fd.get(), mesh.V.data(), sizeof(float) * mesh.V.size()) ||
      !read_exactly(fd.get(), mesh.F.data(), sizeof(int32_t) * mesh.F.size())) {
    throw fail("cannot read the arrays (the file changed while it was read?)");
  }
  if (checksum_of(mesh) != h.checksum) throw fail("checksum mismatch (corrupt file)");
  const int32_t* f = mesh.F.data();
  for (Eigen::Index i = 0; i < mesh.F.size(); ++i) {
    if (f[i] < 0 || static_cast<uint32_t>(f[i]) >= h.num_vertices) {
      throw fail("face " + std::to_string(i / 3) + " has vertex index " + std::to_string(f[i]) +
                 " outside [0, " + std::to_string(h.num_vertices) + ")");
    }
  }
  if (!mesh.V.allFinite()) throw fail("mesh has non-finite vertex positions");
  return mesh;
}

}  // namespace imos::io
