// Triangle meshes at the I/O boundary: reading and writing OBJ, PLY, STL and OFF files, quadric
// decimation and a symmetric Hausdorff distance. The body tool (tools/make_body.py) and the
// object catalog use these; OpenMesh stays inside mesh.cpp.
//
// A mesh is a plain value type (`TriMesh`): #V by 3 float positions and #F by 3 int32 vertex
// indices, row-major so that they cross to numpy without copies. Faces are counter-clockwise
// seen from outside (OpenMesh's and OBJ's convention); the functions here never reorient them.
//
// Errors: a missing, unreadable, corrupt or empty file, an unknown extension or a failed write
// throws imos::IoError whose message starts with the path ("cup.ply: cannot read mesh").
// Bad arguments to decimate / hausdorff_distance (indices out of range, a negative target)
// throw std::invalid_argument.
#ifndef IMOS_IO_MESH_H_
#define IMOS_IO_MESH_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "io/io_error.h"

namespace imos::io {

/// A triangle mesh.
struct TriMesh {
  /// #V by 3 vertex positions (the unit is the file's; imos uses metres).
  Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> V;
  /// #F by 3 vertex indices into V, counter-clockwise seen from outside.
  Eigen::Matrix<int32_t, Eigen::Dynamic, 3, Eigen::RowMajor> F;
};

/// Read a triangle mesh; the format follows the extension (.obj, .ply, .stl, .off, any case).
/// Polygons are fan-triangulated. STL has no shared vertices: equal positions are merged.
/// Vertices that no face uses are dropped.
/// Faces that would make the mesh non-manifold are dropped by OpenMesh (with a warning on
/// stderr).
///
/// @param[in] path  file to read
/// @return the mesh, with #V > 0 and #F > 0
/// @throws IoError naming `path` when the file is missing, unreadable, corrupt, has an unknown
///   extension or holds no triangle.
TriMesh read_mesh(const std::string& path);

/// Write a triangle mesh; the format follows the extension (.obj, .ply, .stl, .off). PLY and
/// STL are written binary, OBJ and OFF as text with 9 significant digits, so float positions
/// survive a round trip bit-exactly. The file appears atomically: the mesh is written to a
/// temporary file beside `path`, which is then renamed over it.
///
/// @param[in] path  file to write
/// @param[in] mesh  #V by 3 positions and #F by 3 indices
/// @throws IoError naming `path` on an unknown extension or a failed write;
///   std::invalid_argument when a face index is out of range.
void write_mesh(const std::string& path, const TriMesh& mesh);

/// Knobs of decimate(). The defaults give plain quadric decimation.
///
/// The edge limits keep short edges where a mesh must bend over a short distance (the body's
/// fingers and joints): a collapse is refused when it would leave an edge at vertex v longer
/// than v's limit, and every edge is checked against the limits of both its ends.
struct DecimateOptions {
  /// #V per-vertex limits on edge length (or empty for none).
  Eigen::VectorXf max_edge_length;
  /// #V per-vertex limits on an edge's extent along axis(v), |e . edge_axis(v)| (or empty), so
  /// that a limb keeps rings along its bone but few vertices around it.
  Eigen::VectorXf max_axial_length;
  /// #V by 3 unit directions for max_axial_length (required with it).
  Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> edge_axis;
  /// A collapse may turn a face normal by at most this many degrees (no fold-overs).
  double max_normal_deviation_deg = 60.0;
  /// Take every collapse from the exact priority queue instead of the first 80 % from random
  /// candidates: slower, but keeps the corners and tips of small meshes (the 300-vertex object
  /// meshes: cube corners, wing tips, where the random phase costs 3-6 mm of Hausdorff distance).
  bool exact = false;
};

/// Simplify a closed or open manifold triangle mesh to `target_vertices` vertices by quadric
/// error half-edge collapses (Garland and Heckbert 1997, OpenMesh's ModQuadric): the first 80 %
/// of the collapses take the best of a few random candidates, the rest follow the exact
/// priority queue (OpenMesh's MixedDecimater); with options.exact, all follow the queue. OpenMesh's collapse test keeps the mesh
/// 2-manifold and its topology (a closed mesh stays closed, genus is kept). Unreferenced
/// vertices are dropped and the arrays compacted.
///
/// The random candidates come from the C library's rand(), which this function reseeds with a
/// fixed value, so the same input always gives the same output (not thread-safe with other
/// users of rand()).
///
/// @param[in] mesh             #V by 3 positions, #F by 3 indices (manifold)
/// @param[in] target_vertices  wanted vertex count; no collapse happens when it is >= #V, and
///   the result stays above it when no legal collapse is left (see options)
/// @param[in] options          edge limits and the normal-deviation guard
/// @return the simplified mesh, #V' by 3 and #F' by 3, faces keeping their orientation
/// @throws std::invalid_argument on a negative target, an index out of range, option arrays
///   whose size is not #V, or faces OpenMesh cannot store (non-manifold, degenerate)
TriMesh decimate(const TriMesh& mesh, int target_vertices, const DecimateOptions& options = {});

/// Symmetric Hausdorff distance between two triangle meshes, approximated from the vertices:
/// max( max_{a in V_A} d(a, surface B), max_{b in V_B} d(b, surface A) ), where d is the exact
/// point-to-triangle distance (found through an AABB tree). Points inside the triangles are
/// not sampled, so it can underestimate the true distance when the farthest point of one
/// surface lies inside a large triangle of it; for a simplified mesh against its dense
/// original (the use here) the dense side's vertices sample the original finely, and the
/// result is within about one original edge length of the exact value.
///
/// @param[in] a  first mesh (#V_A by 3, #F_A by 3), with #F_A > 0
/// @param[in] b  second mesh (#V_B by 3, #F_B by 3), with #F_B > 0
/// @return the distance, in the meshes' unit
/// @throws std::invalid_argument on an empty mesh or an index out of range
double hausdorff_distance(const TriMesh& a, const TriMesh& b);

}  // namespace imos::io

#endif  // IMOS_IO_MESH_H_
