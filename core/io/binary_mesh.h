// imos's own binary mesh file: a TriMesh's two arrays as they lie in memory, behind a small
// header, read back in one go and bit for bit. The object catalog keeps its built meshes in it
// (objects/object_mesh.cpp): reading a 116k-face mesh takes ~2 ms, against ~110 ms for binary
// PLY through OpenMesh, which builds its half-edge structure on the way.
//
// Layout, little-endian (version 1):
//   offset  0  char[8]   magic "IMOSMESH"
//           8  uint32    format version (kBinaryMeshVersion)
//          12  uint32    #V
//          16  uint32    #F
//          20  uint32    0 (reserved)
//          24  uint64    checksum of the bytes from offset 32 to the end (FNV-1a over 64-bit words)
//          32  float32   V, #V by 3, row-major (x, y, z per vertex)
//   32 + 12 #V int32     F, #F by 3, row-major (counter-clockwise corners per face)
// and nothing after. Unlike read_mesh(), nothing is dropped or reordered: unreferenced vertices
// stay, faces keep their corner order.
//
// Errors: the reader checks the magic, the version, the file size against #V and #F, the
// checksum, the indices and that positions are finite, and throws imos::IoError naming the
// file and what is wrong, so that a truncated, corrupt or foreign file is never used.
#ifndef IMOS_IO_BINARY_MESH_H_
#define IMOS_IO_BINARY_MESH_H_

#include <cstdint>
#include <string>

#include "io/mesh.h"

namespace imos::io {

/// The format version written, and the only one read.
inline constexpr uint32_t kBinaryMeshVersion = 1;

/// Writes `mesh` as a binary mesh file; the file appears atomically (io/atomic_file.h).
/// @param[in] path  file to write (any name; the catalog uses .mesh)
/// @param[in] mesh  #V by 3 positions, #F by 3 indices in [0, #V)
/// @throws std::invalid_argument when a face index is out of range, a position is not finite or
///   #V or #F exceeds 2^32 - 1; IoError naming `path` when the write fails
void write_binary_mesh(const std::string& path, const TriMesh& mesh);

/// Reads a binary mesh file written by write_binary_mesh().
/// @param[in] path  file to read
/// @return the mesh exactly as written, with #F > 0
/// @throws IoError naming `path` when the file is missing or unreadable, is not a version-1
///   binary mesh, is truncated or too long, fails its checksum, holds no triangle, has an index
///   out of range or a non-finite position
TriMesh read_binary_mesh(const std::string& path);

}  // namespace imos::io

#endif  // IMOS_IO_BINARY_MESH_H_
