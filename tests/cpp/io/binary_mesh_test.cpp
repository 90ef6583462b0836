// Tests of core/io/binary_mesh.h: the round trip is bit for bit, and every damaged or foreign
// file is refused with an IoError that names it.
#include "io/binary_mesh.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <string>

#include "support/error_of.h"

namespace imos::io {
namespace {

namespace fs = std::filesystem;
using testing_support::error_of;

// A fresh directory per test, removed afterwards.
class BinaryMeshTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("imos_binary_mesh_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::string bytes_of(const std::string& p) const {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  void write_bytes(const std::string& p, const std::string& bytes) const {
    std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
  }

  fs::path dir_;
};

// Two triangles over five vertices, one of them unused, with values a text format or a
// reader that compacts would change: -0, a denormal, the largest float.
TriMesh awkward_mesh() {
  TriMesh m;
  m.V.resize(5, 3);
  m.V << -0.0f, 0.1f, 1e-40f,
      1, 0, std::numeric_limits<float>::max(),
      0, 1, 0,
      7, 7, 7,  // used by no face
      0.3f, -0.7f, 1.0f / 3.0f;
  m.F.resize(2, 3);
  m.F << 2, 0, 1,  // corners in this rotation, not the smallest index first
      4, 2, 1;
  return m;
}

TEST_F(BinaryMeshTest, RoundTripIsBitForBit) {
  const TriMesh m = awkward_mesh();
  write_binary_mesh(path("m.mesh"), m);
  const TriMesh r = read_binary_mesh(path("m.mesh"));
  ASSERT_EQ(r.V.rows(), m.V.rows());
  ASSERT_EQ(r.F.rows(), m.F.rows());
  EXPECT_EQ(std::memcmp(r.V.data(), m.V.data(), sizeof(float) * m.V.size()), 0);
  EXPECT_TRUE(r.F == m.F);
  EXPECT_EQ(fs::file_size(path("m.mesh")), 32u + 12 * 5 + 12 * 2);
}

TEST_F(BinaryMeshTest, WriteReplacesAtomicallyAndLeavesNoTemporaryFile) {
  write_binary_mesh(path("m.mesh"), awkward_mesh());
  TriMesh other = awkward_mesh();
  other.V(0, 0) = 5;
  write_binary_mesh(path("m.mesh"), other);
  EXPECT_EQ(read_binary_mesh(path("m.mesh")).V(0, 0), 5);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

TEST_F(BinaryMeshTest, WriterRefusesWhatTheReaderWould) {
  TriMesh bad = awkward_mesh();
  bad.F(1, 2) = 5;
  EXPECT_NE(error_of<std::invalid_argument>([&] { write_binary_mesh(path("m.mesh"), bad); })
                .find("face 1 has vertex index 5 outside [0, 5)"),
            std::string::npos);
  bad = awkward_mesh();
  bad.V(2, 1) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(error_of<std::invalid_argument>([&] { write_binary_mesh(path("m.mesh"), bad); })
                .find("non-finite"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(path("m.mesh")));
}

TEST_F(BinaryMeshTest, DamagedOrForeignFilesAreRefusedByName) {
  write_binary_mesh(path("good.mesh"), awkward_mesh());
  const std::string good = bytes_of(path("good.mesh"));
  auto expect_refused = [&](const std::string& name, const std::string& bytes,
                            const std::string& what) {
    SCOPED_TRACE(name);
    write_bytes(path(name), bytes);
    const std::string e = error_of<IoError>([&] { read_binary_mesh(path(name)); });
    EXPECT_EQ(e.rfind(path(name) + ": ", 0), 0u) << e;
    EXPECT_NE(e.find(what), std::string::npos) << e;
  };
  expect_refused("empty.mesh", "", "not an imos binary mesh");
  expect_refused("ply.mesh", "ply\nformat binary_little_endian 1.0\nend_header\n" + good,
                 "not an imos binary mesh");
  std::string version = good;
  version[8] = 2;
  expect_refused("version.mesh", version, "binary mesh version 2, expected 1");
  expect_refused("truncated.mesh", good.substr(0, good.size() - 1), "truncated or corrupt");
  expect_refused("long.mesh", good + "x", "truncated or corrupt");
  std::string huge = good;  // #V = 2^32 - 1: refused from the size, before any allocation
  std::memset(&huge[12], 0xff, 4);
  expect_refused("huge.mesh", huge, "truncated or corrupt");
  std::string flipped = good;
  flipped[40] ^= 0x10;  // a bit of the positions
  expect_refused("flipped.mesh", flipped, "checksum mismatch");
  std::string index = good;
  index[good.size() - 4] ^= 0x01;  // a bit of the last index
  expect_refused("index.mesh", index, "checksum mismatch");

  TriMesh no_faces = awkward_mesh();
  no_faces.F.resize(0, 3);
  write_binary_mesh(path("nofaces.mesh"), no_faces);
  EXPECT_NE(error_of<IoError>([&] { read_binary_mesh(path("nofaces.mesh")); }).find("no triangles"),
            std::string::npos);
  EXPECT_NE(error_of<IoError>([&] { read_binary_mesh(path("missing.mesh")); }).find("cannot open"),
            std::string::npos);
  EXPECT_NE(error_of<IoError>([&] { read_binary_mesh(dir_.string()); }).find("not a regular file"),
            std::string::npos);
}

}  // namespace
}  // namespace imos::io
